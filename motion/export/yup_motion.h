// A motion and its skeleton in the y-up frame (CoordinateFrame::kYUpCentered),
// for the exporters whose files are y-up whatever frame the motion was
// generated in (BVH, HTML). Pure; thread-safe.
#ifndef MUGL_MOTION_EXPORT_YUP_MOTION_H_
#define MUGL_MOTION_EXPORT_YUP_MOTION_H_

#include "absl/status/statusor.h"
#include "motion/export/export_context.h"
#include "motion/kinematics.h"
#include "motion/motion.h"

namespace mugl {

// A copy of `motion` in kYUpCentered (motion/frame.h ConvertMotionFrame; a
// motion already y-up is copied as it is). Errors as ConvertMotionFrame.
absl::StatusOr<Motion> MotionInYUp(const Motion& motion,
                                   const ExportContext& context);

}  // namespace mugl

#endif  // MUGL_MOTION_EXPORT_YUP_MOTION_H_
