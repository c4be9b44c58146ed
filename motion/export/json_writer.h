// The JSON export: one document per motion, schema "mugl.motion.v1"
// (docs/formats.md). Floats are written in their shortest form that reads
// back to the same float32; keys in a fixed, documented order, so the same
// motion always gives the same bytes.
//
// Used by ExportMotions (exporter.h) and by the HTML viewer (which embeds the
// same document). Pure; thread-safe.
#ifndef MUGL_MOTION_EXPORT_JSON_WRITER_H_
#define MUGL_MOTION_EXPORT_JSON_WRITER_H_

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "motion/export/export_context.h"
#include "motion/motion.h"

namespace mugl {

// The value of the "schema" key.
inline constexpr char kMotionJsonSchema[] = "mugl.motion.v1";

// nlohmann's JSON with float32 numbers (so they print in float's shortest
// round-trip form) and keys kept in insertion order.
using MotionJson =
    nlohmann::basic_json<nlohmann::ordered_map, std::vector, std::string, bool,
                         std::int64_t, std::uint64_t, float>;

// The document for `motion`, in the motion's own frame: schema, model_version,
// class_id, class_name, seed, index, num_people, num_frames, fps, frame,
// frame_description, units, joint_names, parents, rest_pose (in the motion's
// frame), joints, trajectory and, if the motion has them, rotations. Errors:
// ValidateExportContext, ValidateMotionForExport.
absl::StatusOr<MotionJson> MotionToJson(const Motion& motion,
                                        const ExportContext& context);

// MotionToJson(...) dumped compactly (invalid UTF-8 replaced by U+FFFD),
// followed by a newline.
absl::StatusOr<std::string> MotionJsonText(const Motion& motion,
                                           const ExportContext& context);

}  // namespace mugl

#endif  // MUGL_MOTION_EXPORT_JSON_WRITER_H_
