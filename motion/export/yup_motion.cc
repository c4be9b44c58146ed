#include "motion/export/yup_motion.h"

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "motion/export/export_context.h"
#include "motion/frame.h"
#include "motion/motion.h"

namespace mugl {

absl::StatusOr<Motion> MotionInYUp(const Motion& motion,
                                   const ExportContext& context) {
  Motion copy = motion;
  absl::Status status = ConvertMotionFrame(&copy, context.skeleton);
  if (!status.ok()) return status;
  return copy;
}

}  // namespace mugl
