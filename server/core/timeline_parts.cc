#include "server/core/timeline_parts.h"

#include <algorithm>
#include <cstddef>
#include <string>
#include <vector>

#include "server/core/proto_conversion.h"

namespace mugl::server {
namespace {

// Frames [first, first + count) of `motion` (only those frames copied).
Motion Slice(const Motion& motion, int first, int count) {
  Motion out;
  out.index = motion.index;
  out.seed = motion.seed;
  out.class_id = motion.class_id;
  out.num_people = motion.num_people;
  out.num_frames = count;
  out.fps = motion.fps;
  out.frame = motion.frame;
  out.viewpoint = motion.viewpoint;
  out.upsampled = motion.upsampled;
  const auto cut = [&](const std::vector<float>& all, std::vector<float>* to) {
    if (all.empty() || motion.num_frames == 0) return;
    const size_t per_frame =
        all.size() / static_cast<size_t>(motion.num_frames);
    to->assign(
        all.begin() + static_cast<ptrdiff_t>(per_frame * first),
        all.begin() + static_cast<ptrdiff_t>(per_frame * (first + count)));
  };
  cut(motion.joints, &out.joints);
  cut(motion.trajectory, &out.trajectory);
  cut(motion.rotations, &out.rotations);
  return out;
}

}  // namespace

std::vector<v1::TimelinePart> TimelineToParts(const Timeline& timeline,
                                              const TimelineJob& job,
                                              int frames_per_part) {
  frames_per_part = std::max(frames_per_part, 1);
  const Motion& motion = timeline.motion;
  std::vector<v1::TimelinePart> parts;
  int first = 0;
  do {
    const int count = std::min(frames_per_part, motion.num_frames - first);
    v1::TimelinePart& part = parts.emplace_back();
    part.set_first_frame(first);
    part.set_total_frames(motion.num_frames);
    MotionToProto(Slice(motion, first, count), *job.model, job.spec.viewpoint,
                  job.spec.options, part.mutable_motion());
    first += count;
  } while (first < motion.num_frames);
  v1::TimelinePart& head = parts.front();
  for (const TimelineSegmentRange& range : timeline.segments) {
    v1::TimelineSegmentRange* out = head.add_segments();
    out->set_class_id(range.class_id);
    const std::vector<std::string>& names = job.model->manifest().class_names;
    if (range.class_id >= 0 &&
        static_cast<size_t>(range.class_id) < names.size()) {
      out->set_class_name(names[range.class_id]);
    }
    out->set_first_frame(range.first_frame);
    out->set_num_frames(range.num_frames);
  }
  return parts;
}

}  // namespace mugl::server
