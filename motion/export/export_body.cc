#include "motion/export/export_body.h"

#include <memory>
#include <string>
#include <utility>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_format.h"
#include "motion/body/body_model.h"
#include "motion/body/body_shape.h"
#include "motion/kinematics.h"

namespace mugl {

absl::StatusOr<std::shared_ptr<const BodyShape>> FitBodyForExport(
    const SmplxBodyModel& model, const Skeleton& skeleton, int num_betas) {
  absl::StatusOr<BodyShape> shape = FitBodyShape(model, skeleton, num_betas);
  if (!shape.ok()) {
    return absl::Status(
        shape.status().code(),
        absl::StrFormat("%s: %s", model.source, shape.status().message()));
  }
  return std::make_shared<const BodyShape>(*std::move(shape));
}

std::string DescribeBodyFit(const BodyShape& shape) {
  return absl::StrFormat(
      "%s: %d betas fitted to the checkpoint's rest joints, residual rms "
      "%.1f mm, max %.1f mm",
      shape.model_source, static_cast<int>(shape.betas.size()),
      shape.fit_rms_m * 1000, shape.fit_max_m * 1000);
}

}  // namespace mugl
