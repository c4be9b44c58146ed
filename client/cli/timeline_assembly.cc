#include "client/cli/timeline_assembly.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "client/cli/motion_conversion.h"

namespace mugl::client {
namespace {

// Whether `next` carries the same timeline fields as `first`.
bool SameTimeline(const Motion& first, const Motion& next) {
  return next.index == first.index && next.seed == first.seed &&
         next.class_id == first.class_id &&
         next.num_people == first.num_people && next.fps == first.fps &&
         next.frame == first.frame && next.viewpoint == first.viewpoint &&
         next.upsampled == first.upsampled &&
         next.rotations.empty() == first.rotations.empty();
}

void Append(const std::vector<float>& from, std::vector<float>* to) {
  to->insert(to->end(), from.begin(), from.end());
}

}  // namespace

absl::Status TimelineAssembler::AddFirst(const v1::TimelinePart& part,
                                         Motion motion) {
  if (part.first_frame() != 0) {
    return absl::DataLossError(absl::StrCat("the first part starts at frame ",
                                            part.first_frame(), ", not 0"));
  }
  if (part.total_frames() < 1) {
    return absl::DataLossError(
        absl::StrCat("the timeline has ", part.total_frames(), " frames"));
  }
  if (part.segments_size() < 1) {
    return absl::DataLossError("the first part names no segments");
  }
  AssembledTimeline timeline;
  int next = 0;
  for (int s = 0; s < part.segments_size(); ++s) {
    const v1::TimelineSegmentRange& range = part.segments(s);
    if (range.first_frame() != next || range.num_frames() < 1) {
      return absl::DataLossError(absl::StrCat(
          "segment ", s, " covers frames ", range.first_frame(), " + ",
          range.num_frames(), " where frame ", next, " was due"));
    }
    TimelineSegmentRange out;
    out.class_id = range.class_id();
    out.first_frame = range.first_frame();
    out.num_frames = range.num_frames();
    timeline.segments.push_back(out);
    next += range.num_frames();
  }
  if (next != part.total_frames()) {
    return absl::DataLossError(absl::StrCat(
        "the segments cover ", next, " frames of ", part.total_frames()));
  }
  timeline.stamp = StampOf(part.motion());
  timeline.motion = std::move(motion);
  total_frames_ = part.total_frames();
  timeline_ = std::move(timeline);
  return absl::OkStatus();
}

absl::Status TimelineAssembler::Add(const v1::TimelinePart& part) {
  absl::StatusOr<Motion> motion = MotionFromProto(part.motion());
  if (!motion.ok()) return motion.status();
  const int frames = motion->num_frames;
  if (!timeline_.has_value()) {
    if (absl::Status first = AddFirst(part, *std::move(motion)); !first.ok()) {
      return first;
    }
    num_joints_ = part.motion().num_joints();
  } else {
    Motion& whole = timeline_->motion;
    if (part.first_frame() != frames_) {
      return absl::DataLossError(
          absl::StrCat("a part starts at frame ", part.first_frame(),
                       " where frame ", frames_, " was due"));
    }
    if (part.segments_size() != 0 || part.total_frames() != total_frames_) {
      return absl::DataLossError(
          "a later part names segments or another total");
    }
    if (!SameTimeline(whole, *motion) ||
        part.motion().num_joints() != num_joints_ ||
        StampOf(part.motion()) != timeline_->stamp) {
      return absl::DataLossError(
          "the parts of one timeline disagree on its fields");
    }
    Append(motion->joints, &whole.joints);
    Append(motion->trajectory, &whole.trajectory);
    Append(motion->rotations, &whole.rotations);
  }
  if (frames_ + frames > total_frames_) {
    return absl::DataLossError(
        absl::StrCat("frames past the timeline's ", total_frames_));
  }
  frames_ += frames;
  timeline_->motion.num_frames = frames_;
  return absl::OkStatus();
}

absl::StatusOr<AssembledTimeline> TimelineAssembler::Finish() && {
  if (!timeline_.has_value()) {
    return absl::DataLossError("the server sent no part of the timeline");
  }
  if (frames_ != total_frames_) {
    return absl::DataLossError(absl::StrCat("the server ended the call after ",
                                            frames_, " of ", total_frames_,
                                            " frames; nothing was written"));
  }
  return *std::move(timeline_);
}

}  // namespace mugl::client
