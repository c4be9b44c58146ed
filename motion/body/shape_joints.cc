#include "motion/body/shape_joints.h"

#include <algorithm>
#include <cmath>
#include <cstddef>

#include "absl/strings/str_cat.h"
#include "motion/kinematics.h"

namespace mugl {

int SmplxShapeColumns(const SmplxBodyModel& model) {
  if (model.num_shape_dirs >= 300) return 300;
  return std::min(model.num_shape_dirs, 10);
}

absl::StatusOr<std::vector<double>> SmplxShapeJoints(
    const SmplxBodyModel& model, absl::Span<const double> betas) {
  const int64_t v = model.num_vertices;
  const int64_t s = model.num_shape_dirs;
  if (v <= 0 || s < 0 ||
      model.v_template.size() != static_cast<size_t>(v * 3) ||
      model.shapedirs.size() != static_cast<size_t>(v * 3 * s) ||
      model.j_regressor.size() !=
          static_cast<size_t>(int64_t{kSmplxNumJoints} * v)) {
    return absl::InvalidArgumentError(
        absl::StrCat(model.source, ": body model arrays do not match V = ", v,
                     " vertices and ", s, " shape directions"));
  }
  const int columns = SmplxShapeColumns(model);
  for (size_t i = 0; i < betas.size(); ++i) {
    if (!std::isfinite(betas[i])) {
      return absl::InvalidArgumentError(
          absl::StrCat("betas[", i, "] is not finite"));
    }
    if (static_cast<int>(i) >= columns && betas[i] != 0.0) {
      return absl::InvalidArgumentError(absl::StrCat(
          "betas has ", betas.size(), " values but the body model ",
          model.source, " has ", columns, " shape directions, and betas[", i,
          "] = ", betas[i], " is not zero"));
    }
  }
  const int used = std::min<int>(columns, static_cast<int>(betas.size()));
  // The shaped vertices, then the regressor's 24 first rows.
  std::vector<double> shaped(model.v_template);
  for (int64_t k = 0; k < v * 3; ++k) {
    const double* dirs = model.shapedirs.data() + k * s;
    double sum = 0;
    for (int b = 0; b < used; ++b) sum += dirs[b] * betas[b];
    shaped[k] += sum;
  }
  std::vector<double> joints(kMuglNumJoints * 3, 0.0);
  for (int j = 0; j < kMuglNumJoints; ++j) {
    const double* row = model.j_regressor.data() + j * v;
    double x = 0, y = 0, z = 0;
    for (int64_t i = 0; i < v; ++i) {
      if (row[i] == 0.0) continue;  // the regressor is sparse
      x += row[i] * shaped[i * 3];
      y += row[i] * shaped[i * 3 + 1];
      z += row[i] * shaped[i * 3 + 2];
    }
    joints[j * 3] = x;
    joints[j * 3 + 1] = y;
    joints[j * 3 + 2] = z;
  }
  return joints;
}

}  // namespace mugl
