#include "motion/export/timeline_files.h"

#include <string>

#include "absl/strings/str_cat.h"
#include "motion/export/json_writer.h"
#include "motion/file_io.h"

namespace mugl {

std::string TimelineFileStem(uint64_t seed) {
  return absl::StrCat("timeline_seed", seed);
}

std::string TimelineSegmentsJsonText(
    const Motion& motion, absl::Span<const TimelineSegmentRange> segments,
    const ExportContext& context) {
  MotionJson document = MotionJson::object();
  document["schema"] = kTimelineSegmentsSchema;
  document["seed"] = motion.seed;
  document["fps"] = motion.fps;
  document["total_frames"] = motion.num_frames;
  MotionJson list = MotionJson::array();
  for (const TimelineSegmentRange& range : segments) {
    MotionJson entry = MotionJson::object();
    entry["class_id"] = range.class_id;
    entry["class_name"] = ClassNameOf(range.class_id, context);
    entry["first_frame"] = range.first_frame;
    entry["num_frames"] = range.num_frames;
    list.push_back(std::move(entry));
  }
  document["segments"] = std::move(list);
  return document.dump(-1, ' ', false,
                       nlohmann::detail::error_handler_t::replace) +
         "\n";
}

absl::StatusOr<std::string> WriteTimelineSegmentsFile(
    const std::string& out_dir, const Motion& motion,
    absl::Span<const TimelineSegmentRange> segments,
    const ExportContext& context) {
  if (absl::Status made = EnsureDirectory(out_dir); !made.ok()) return made;
  const std::string path =
      JoinPath(out_dir, TimelineFileStem(motion.seed) + ".segments.json");
  absl::Status written = WriteFileAtomically(
      path, TimelineSegmentsJsonText(motion, segments, context));
  if (!written.ok()) return written;
  return path;
}

}  // namespace mugl
