// The user's SMPL-X body for the exporters (--body-model FILE in mugl-client
// and mugl-sample): the model file read and checked (motion/body/body_model.h),
// betas fitted to the checkpoint's skeleton (motion/body/body_shape.h), ready
// for ExportContext::body. Called once per program run, before any file is
// written, so a bad model file stops the run with nothing written. Pure;
// thread-safe.
#ifndef MUGL_MOTION_EXPORT_EXPORT_BODY_H_
#define MUGL_MOTION_EXPORT_EXPORT_BODY_H_

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "motion/body/body_model.h"
#include "motion/body/body_shape.h"
#include "motion/kinematics.h"

namespace mugl {

// The betas fitted when the user does not say (--num-betas): the smplx
// package's default.
inline constexpr int kDefaultFittedBetas = 10;

// FitBodyShape(model, skeleton, num_betas) as a shared value. Errors name the
// model's file.
absl::StatusOr<std::shared_ptr<const BodyShape>> FitBodyForExport(
    const SmplxBodyModel& model, const Skeleton& skeleton, int num_betas);

// A one-line description of the fit for the programs' logs: the file, the
// betas, the residual ("SMPLX_NEUTRAL.npz: 10 betas fitted to the
// checkpoint's rest joints, residual rms 4.1 mm, max 9.0 mm").
std::string DescribeBodyFit(const BodyShape& shape);

}  // namespace mugl

#endif  // MUGL_MOTION_EXPORT_EXPORT_BODY_H_
