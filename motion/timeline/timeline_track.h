// One person's composed native frames (local joint rotations and the
// skeleton's translation, as in Motion), the state a following clip must
// continue (its last two frames' joints by forward kinematics, its
// extrapolated heading and root position), and appending a placed piece of a
// candidate clip with the seam inertialized (timeline_blend.h).
//
// Callers: timeline_match.cc, timeline_compose.cc (and tests). Value types;
// not synchronised (one composition per thread).
#ifndef MUGL_MOTION_TIMELINE_TIMELINE_TRACK_H_
#define MUGL_MOTION_TIMELINE_TIMELINE_TRACK_H_

#include <vector>

#include "motion/kinematics.h"
#include "motion/motion.h"
#include "motion/timeline/timeline_geometry.h"

namespace mugl {

struct PersonTrack {
  int num_frames = 0;
  std::vector<float> rotations;     // num_frames x J x 4
  std::vector<float> translations;  // num_frames x 3
};

// What the next clip of a track continues.
struct TrackEnd {
  bool present = false;       // the track has at least one frame
  bool has_velocity = false;  // ... and at least two
  std::vector<float> joints_prev, joints_last;  // J x 3 each (global)
  float heading_next = 0;          // the last heading plus its last change
  float root_next[3] = {0, 0, 0};  // the last root joint plus its last step
};

// Global joints (J x 3) of frame `frame` of the track by forward kinematics.
void TrackJoints(const Skeleton& skeleton, const PersonTrack& track, int frame,
                 float* joints);

TrackEnd ComputeTrackEnd(const Skeleton& skeleton, const PersonTrack& track);

// Seam windows, in native frames.
struct BlendWindows {
  float rotation = 8;
  float translation = 12;
};

// Appends frames 0 .. frames-1 of person `person` of `clip` (camera frame,
// with rotations), placed by `placement`; if the track has frames, the seam
// is inertialized over `windows`.
void AppendPlacedPiece(const Skeleton& skeleton, const Motion& clip, int person,
                       int frames, const Placement& placement,
                       const BlendWindows& windows, PersonTrack* track);

}  // namespace mugl

#endif  // MUGL_MOTION_TIMELINE_TIMELINE_TRACK_H_
