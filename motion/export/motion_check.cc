#include "motion/export/motion_check.h"

#include <cmath>
#include <cstddef>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "motion/export/export_context.h"
#include "motion/motion.h"

namespace mugl {
namespace {

absl::Status CheckArray(const Motion& motion, const char* name,
                        const std::vector<float>& values, size_t expected) {
  if (values.size() != expected) {
    return absl::InvalidArgumentError(
        absl::StrCat("motion ", motion.index, ": ", name, " has ",
                     values.size(), " values, expected ", expected));
  }
  for (size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      return absl::InvalidArgumentError(absl::StrCat(
          "motion ", motion.index, ": ", name, "[", i, "] is not finite"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::Status ValidateMotionForExport(const Motion& motion,
                                     const ExportContext& context) {
  if (motion.num_people < 1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "motion ", motion.index, ": num_people is ", motion.num_people));
  }
  if (motion.num_frames < 0) {
    return absl::InvalidArgumentError(absl::StrCat(
        "motion ", motion.index, ": num_frames is ", motion.num_frames));
  }
  if (!std::isfinite(motion.fps) || motion.fps <= 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("motion ", motion.index, ": fps is ", motion.fps));
  }
  if (motion.frame != CoordinateFrame::kCamera &&
      motion.frame != CoordinateFrame::kYUpCentered) {
    return absl::InvalidArgumentError(
        absl::StrCat("motion ", motion.index, ": unknown coordinate frame"));
  }
  const size_t slots = static_cast<size_t>(motion.num_frames) *
                       static_cast<size_t>(motion.num_people);
  const size_t joints = static_cast<size_t>(context.skeleton.num_joints());
  absl::Status status =
      CheckArray(motion, "joints", motion.joints, slots * joints * 3);
  if (!status.ok()) return status;
  status = CheckArray(motion, "trajectory", motion.trajectory, slots * 3);
  if (!status.ok()) return status;
  if (!motion.rotations.empty()) {
    status =
        CheckArray(motion, "rotations", motion.rotations, slots * joints * 4);
  }
  return status;
}

absl::Status RequireRotations(const Motion& motion,
                              absl::string_view format_name) {
  if (!motion.rotations.empty()) return absl::OkStatus();
  return absl::FailedPreconditionError(
      absl::StrCat("motion ", motion.index, ": ", format_name,
                   " needs the joint rotations; generate with rotations "
                   "included"));
}

}  // namespace mugl
