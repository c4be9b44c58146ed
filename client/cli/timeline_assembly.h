// The TimelinePart messages of one GenerateTimeline call put back together
// into the timeline's one Motion and its segment ranges, checked as they
// arrive: the first part carries the segments and the total frame count;
// each part's first_frame is where the previous one ended; every part has
// the same timeline fields (people, joints, fps, frame, seed, viewpoint,
// upsampled, rotations or not, model); the segments are contiguous from
// frame 0 and cover the total; the frames add up to the total. Anything
// else is DataLoss, and the command writes nothing.
//
// Who may call it: the timeline command, and tests. Not synchronised (one
// call's reader thread).
#ifndef MUGL_CLIENT_CLI_TIMELINE_ASSEMBLY_H_
#define MUGL_CLIENT_CLI_TIMELINE_ASSEMBLY_H_

#include <optional>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/cli/model_session.h"
#include "motion/motion.h"
#include "motion/timeline/timeline_compose.h"
#include "mugl/v1/motion.pb.h"

namespace mugl::client {

struct AssembledTimeline {
  Motion motion;  // every frame
  std::vector<TimelineSegmentRange> segments;
  ModelStamp stamp;  // the model version that made it
};

class TimelineAssembler {
 public:
  // Appends the next part; DataLoss (or InvalidArgument from
  // MotionFromProto) if it cannot follow the parts so far.
  absl::Status Add(const v1::TimelinePart& part);

  // The whole timeline; DataLoss if no part came or the frames fall short
  // of the total.
  absl::StatusOr<AssembledTimeline> Finish() &&;

  // Frames received so far.
  int frames() const { return frames_; }

 private:
  absl::Status AddFirst(const v1::TimelinePart& part, Motion motion);

  std::optional<AssembledTimeline> timeline_;
  int total_frames_ = 0;
  int num_joints_ = 0;
  int frames_ = 0;
};

}  // namespace mugl::client

#endif  // MUGL_CLIENT_CLI_TIMELINE_ASSEMBLY_H_
