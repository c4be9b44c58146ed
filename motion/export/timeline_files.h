// How a timeline's files are named and what its segments file says (issue
// 24): a timeline is one motion, exported with ExportContext::file_stem =
// TimelineFileStem(seed) ("timeline_seed7": timeline_seed7.json,
// timeline_seed7.glb, timeline_seed7_p1.npz ...), and beside its files
// "timeline_seed7.segments.json", each segment's class and frame range:
//
//   {"schema":"mugl.timeline_segments.v1","seed":7,"fps":30.0,
//    "total_frames":301,"segments":[{"class_id":57,
//    "class_name":"walking towards","first_frame":0,"num_frames":120},...]}
//
// (one line, keys in that order, a newline at the end). mugl-client
// (ranges from the server's TimelinePart) and mugl-sample (from the
// in-process composer) write it with the same function, so the same
// timeline gives the same bytes.
//
// Callers: mugl-client's timeline command, mugl-sample. Pure, except
// WriteTimelineSegmentsFile (one file); thread-safe.
#ifndef MUGL_MOTION_EXPORT_TIMELINE_FILES_H_
#define MUGL_MOTION_EXPORT_TIMELINE_FILES_H_

#include <cstdint>
#include <string>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "motion/export/export_context.h"
#include "motion/motion.h"
#include "motion/timeline/timeline_compose.h"

namespace mugl {

// The value of the segments file's "schema" key.
inline constexpr char kTimelineSegmentsSchema[] = "mugl.timeline_segments.v1";

// "timeline_seed<seed>".
std::string TimelineFileStem(uint64_t seed);

// The segments file's document for the timeline `motion` (its seed, fps and
// frames) made of `segments`; class names are ClassNameOf(...).
std::string TimelineSegmentsJsonText(
    const Motion& motion, absl::Span<const TimelineSegmentRange> segments,
    const ExportContext& context);

// Writes TimelineSegmentsJsonText(...) atomically as
// "<out_dir>/<TimelineFileStem(motion.seed)>.segments.json" (out_dir
// created if missing); returns the path. Internal if it cannot.
absl::StatusOr<std::string> WriteTimelineSegmentsFile(
    const std::string& out_dir, const Motion& motion,
    absl::Span<const TimelineSegmentRange> segments,
    const ExportContext& context);

}  // namespace mugl

#endif  // MUGL_MOTION_EXPORT_TIMELINE_FILES_H_
