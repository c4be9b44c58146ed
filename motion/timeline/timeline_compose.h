// Phase two of a timeline (issue 24): one continuous Motion from the
// candidates the plan (timeline_plan.h) asked for. Segment by segment, the
// candidate whose start best continues the composed end is chosen (motion
// matching: pose, joint velocities and the two people's relative placement,
// timeline_match.h), placed so its root trajectory continues the previous
// one (position and heading about the vertical axis), and joined by
// inertializing the joint rotations and translations over a short window
// (timeline_blend.h); a duration past one clip chains clips of the same
// class, and the last clip of a segment is trimmed to the frame. In a
// two-person timeline person 2 plays the segment's own second person, or,
// in a one-person segment, chained idle clips of a calm one-person class
// that continue where it was. Joints come from forward kinematics of the
// blended rotations, so bones keep their lengths. Then the output options:
// 4x upsampling (motion/upsample.h) of the composed native motion, the frame
// (motion/frame.h), rotations dropped unless asked for. docs/timelines.md
// explains the method and its choices.
//
// Deterministic: the same inputs give the same bytes (one thread, fixed
// order of operations).
//
// Callers: model/timeline_generator.cc, the server (after running the plan
// through its batcher), tests and benchmarks. Pure function; thread-safe.
#ifndef MUGL_MOTION_TIMELINE_TIMELINE_COMPOSE_H_
#define MUGL_MOTION_TIMELINE_TIMELINE_COMPOSE_H_

#include <vector>

#include "absl/status/statusor.h"
#include "motion/kinematics.h"
#include "motion/motion.h"
#include "motion/timeline/timeline_spec.h"
#include "motion/timeline/timeline_track.h"

namespace mugl {

// Where a segment is in the output motion: frames first_frame ..
// first_frame + num_frames - 1 (output frames: 30 fps when upsampled). The
// ranges are contiguous and cover every frame; a requested duration is met
// exactly (to the output frame). The content's seam lies on a native frame,
// so when upsampled it is within 2 output frames of first_frame.
struct TimelineSegmentRange {
  int class_id = 0;
  int first_frame = 0;
  int num_frames = 0;
};

// Where one person's next clip starts (a seam, blended from this frame on):
// segment boundaries and the joins of chained clips. For diagnostics, the
// quality benchmark and tests; output frames.
struct TimelineSeam {
  int person = 0;
  int frame = 0;
};

struct Timeline {
  Motion motion;
  std::vector<TimelineSegmentRange> segments;
  std::vector<TimelineSeam> seams;  // by person, then frame
};

// `candidates[i]` are the motions of PlanTimelineCandidates(spec,
// people_per_class)[i], exactly `count` of them, native, camera frame, with
// rotations and joints. `camera_skeleton` is the model's (Generator::
// skeleton()); people_per_class the manifest's class_num_people.
// InvalidArgument if the spec is invalid (ValidateTimelineSpec with limits
// of 1024 segments and 3600 s, which only bound memory: the caller checks
// its own limits before generating) or the candidates do not match the
// plan (count, class, people, native camera frame, rotations and joints).
absl::StatusOr<Timeline> ComposeTimeline(
    const TimelineSpec& spec, const Skeleton& camera_skeleton,
    const std::vector<int>& people_per_class,
    const std::vector<std::vector<Motion>>& candidates);

// The composer's tuning, for the quality benchmark and its plots (a window
// of 0 is a hard cut); ComposeTimeline uses the defaults.
struct TimelineComposeOptions {
  BlendWindows windows;
};
absl::StatusOr<Timeline> ComposeTimelineWithOptions(
    const TimelineSpec& spec, const Skeleton& camera_skeleton,
    const std::vector<int>& people_per_class,
    const std::vector<std::vector<Motion>>& candidates,
    const TimelineComposeOptions& options);

}  // namespace mugl

#endif  // MUGL_MOTION_TIMELINE_TIMELINE_COMPOSE_H_
