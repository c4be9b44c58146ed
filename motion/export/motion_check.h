// The check every exporter runs on a motion before writing it: array sizes
// consistent with its frames, people and the context's skeleton, finite
// values, a positive frame rate. Pure; thread-safe; any code may call it.
#ifndef MUGL_MOTION_EXPORT_MOTION_CHECK_H_
#define MUGL_MOTION_EXPORT_MOTION_CHECK_H_

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "motion/export/export_context.h"
#include "motion/motion.h"

namespace mugl {

// InvalidArgument, naming the motion's index and the field, unless
// num_people >= 1, num_frames >= 0, fps is finite and > 0, joints has
// num_frames * num_people * J * 3 values, trajectory num_frames * num_people
// * 3, rotations none or num_frames * num_people * J * 4 (J = the context's
// joint count), and every value is finite. Assumes a valid context
// (ValidateExportContext).
absl::Status ValidateMotionForExport(const Motion& motion,
                                     const ExportContext& context);

// FailedPrecondition "motion <index>: <format> needs the joint rotations;
// generate with rotations included" if the motion has none (the formats that
// animate a skeleton: BVH, glTF); OK otherwise.
absl::Status RequireRotations(const Motion& motion,
                              absl::string_view format_name);

}  // namespace mugl

#endif  // MUGL_MOTION_EXPORT_MOTION_CHECK_H_
