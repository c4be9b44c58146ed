#include "motion/body/body_shape.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace mugl {
namespace {

constexpr int kMaxBetas = 300;
constexpr int kFitEquations = kMuglNumJoints * 3;
constexpr double kRidge = 1e-9;

// In-place Cholesky of the n x n symmetric matrix `a` (row-major; the lower
// triangle receives L). False if a pivot is not clearly positive.
bool Cholesky(std::vector<double>* a, int n) {
  std::vector<double>& m = *a;
  double largest = 0;
  for (int i = 0; i < n; ++i) largest = std::max(largest, m[i * n + i]);
  if (!(largest > 0)) return false;
  for (int j = 0; j < n; ++j) {
    double d = m[j * n + j];
    for (int k = 0; k < j; ++k) d -= m[j * n + k] * m[j * n + k];
    if (!(d > 1e-12 * largest)) return false;
    d = std::sqrt(d);
    m[j * n + j] = d;
    for (int i = j + 1; i < n; ++i) {
      double s = m[i * n + j];
      for (int k = 0; k < j; ++k) s -= m[i * n + k] * m[j * n + k];
      m[i * n + j] = s / d;
    }
  }
  return true;
}

// Solves L L^T x = b with the factor from Cholesky.
std::vector<double> CholeskySolve(const std::vector<double>& l, int n,
                                  std::vector<double> b) {
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < i; ++k) b[i] -= l[i * n + k] * b[k];
    b[i] /= l[i * n + i];
  }
  for (int i = n; i-- > 0;) {
    for (int k = i + 1; k < n; ++k) b[i] -= l[k * n + i] * b[k];
    b[i] /= l[i * n + i];
  }
  return b;
}

// Joint j's nearest ancestor among the first 24 (j itself if it is one).
int BodyAncestor(const std::vector<int>& parents, int j) {
  while (j >= kMuglNumJoints) j = parents[j];
  return j;
}

}  // namespace

absl::StatusOr<BodyShape> FitBodyShape(const SmplxBodyModel& model,
                                       const Skeleton& skeleton,
                                       int num_betas) {
  if (skeleton.num_joints() != kMuglNumJoints ||
      skeleton.rest_pose.size() != size_t{kMuglNumJoints} * 3) {
    return absl::InvalidArgumentError(
        absl::StrCat("body fit: the skeleton has ", skeleton.num_joints(),
                     " joints, not ", kMuglNumJoints));
  }
  const int max_betas = std::min(model.num_shape_dirs, kMaxBetas);
  if (num_betas < 1 || num_betas > max_betas) {
    return absl::InvalidArgumentError(absl::StrCat("body fit: ", num_betas,
                                                   " betas; ", model.source,
                                                   " allows 1 to ", max_betas));
  }
  const size_t nv = static_cast<size_t>(model.num_vertices);
  const size_t ns = static_cast<size_t>(model.num_shape_dirs);
  const int nb = num_betas;
  if (model.v_template.size() != nv * 3 ||
      model.shapedirs.size() != nv * 3 * ns ||
      model.j_regressor.size() != nv * kSmplxNumJoints ||
      model.weights.size() != nv * kSmplxNumJoints ||
      model.parents.size() != size_t{kSmplxNumJoints} ||
      model.faces.size() % 3 != 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("body fit: ", model.source,
                     " is not a model ParseSmplxBodyModel made"));
  }

  // The regressor's nonzeros for the first 24 joints (it is sparse).
  std::vector<std::vector<std::pair<size_t, double>>> rows(kMuglNumJoints);
  for (int j = 0; j < kMuglNumJoints; ++j) {
    for (size_t v = 0; v < nv; ++v) {
      const double a = model.j_regressor[j * nv + v];
      if (a != 0) rows[j].emplace_back(v, a);
    }
  }
  // J0 = A v_template and D[(j, k), b] = A shapedirs[:, k, b].
  std::vector<double> y(kFitEquations), d(size_t{kFitEquations} * nb, 0.0);
  for (int j = 0; j < kMuglNumJoints; ++j) {
    for (int k = 0; k < 3; ++k) {
      double j0 = 0;
      double* drow = d.data() + (j * 3 + k) * nb;
      for (const auto& [v, a] : rows[j]) {
        j0 += a * model.v_template[v * 3 + k];
        const double* dirs = model.shapedirs.data() + (v * 3 + k) * ns;
        for (int b = 0; b < nb; ++b) drow[b] += a * dirs[b];
      }
      y[j * 3 + k] = skeleton.rest_pose[j * 3 + k] - j0;
    }
  }
  // The translation eliminated: centre every axis over the joints.
  for (int k = 0; k < 3; ++k) {
    double mean_y = 0;
    std::vector<double> mean_d(nb, 0.0);
    for (int j = 0; j < kMuglNumJoints; ++j) {
      mean_y += y[j * 3 + k];
      for (int b = 0; b < nb; ++b) mean_d[b] += d[(j * 3 + k) * nb + b];
    }
    mean_y /= kMuglNumJoints;
    for (int j = 0; j < kMuglNumJoints; ++j) {
      y[j * 3 + k] -= mean_y;
      for (int b = 0; b < nb; ++b) {
        d[(j * 3 + k) * nb + b] -= mean_d[b] / kMuglNumJoints;
      }
    }
  }
  // Normal equations.
  std::vector<double> normal(static_cast<size_t>(nb) * nb, 0.0), rhs(nb, 0.0);
  for (int e = 0; e < kFitEquations; ++e) {
    const double* row = d.data() + e * nb;
    for (int a = 0; a < nb; ++a) {
      rhs[a] += row[a] * y[e];
      for (int b = 0; b <= a; ++b) normal[a * nb + b] += row[a] * row[b];
    }
  }
  for (int a = 0; a < nb; ++a) {
    for (int b = a + 1; b < nb; ++b) normal[a * nb + b] = normal[b * nb + a];
  }
  BodyShape shape;
  shape.model_source = model.source;
  std::vector<double> factor = normal;
  if (nb > kFitEquations - 3 || !Cholesky(&factor, nb)) {
    double largest = 0;
    for (int a = 0; a < nb; ++a) {
      largest = std::max(largest, normal[a * nb + a]);
    }
    if (!(largest > 0)) largest = 1;  // no direction moves the joints
    factor = normal;
    for (int a = 0; a < nb; ++a) factor[a * nb + a] += kRidge * largest;
    shape.fit_ridge = kRidge;
    if (!Cholesky(&factor, nb)) {
      return absl::InvalidArgumentError(
          absl::StrCat("body fit: the normal equations of ", model.source,
                       " are singular even with a ridge"));
    }
  }
  shape.betas = CholeskySolve(factor, nb, rhs);

  // The shaped mesh and its joints (smplx: J = A (v_template + S betas)).
  std::vector<double> shaped(nv * 3);
  shape.rest_vertices.resize(nv * 3);
  for (size_t i = 0; i < nv * 3; ++i) {
    double p = model.v_template[i];
    const double* dirs = model.shapedirs.data() + i * ns;
    for (int b = 0; b < nb; ++b) p += dirs[b] * shape.betas[b];
    shaped[i] = p;
    shape.rest_vertices[i] = static_cast<float>(p);
  }
  shape.rest_joints.assign(size_t{kMuglNumJoints} * 3, 0.0);
  for (int j = 0; j < kMuglNumJoints; ++j) {
    for (const auto& [v, a] : rows[j]) {
      for (int k = 0; k < 3; ++k) {
        shape.rest_joints[j * 3 + k] += a * shaped[v * 3 + k];
      }
    }
  }
  // The fit's residual after its best translation.
  double tau[3];
  for (int k = 0; k < 3; ++k) {
    double sum = 0;
    for (int j = 0; j < kMuglNumJoints; ++j) {
      sum += skeleton.rest_pose[j * 3 + k] - shape.rest_joints[j * 3 + k];
    }
    tau[k] = sum / kMuglNumJoints;
  }
  double squares = 0;
  for (int j = 0; j < kMuglNumJoints; ++j) {
    double r2 = 0;
    for (int k = 0; k < 3; ++k) {
      const double r =
          shape.rest_joints[j * 3 + k] + tau[k] - skeleton.rest_pose[j * 3 + k];
      r2 += r * r;
    }
    squares += r2;
    shape.fit_max_m = std::max(shape.fit_max_m, std::sqrt(r2));
  }
  shape.fit_rms_m = std::sqrt(squares / kMuglNumJoints);

  shape.faces = model.faces;

  // Weights folded onto the 24 joints, the largest kMaxSkinInfluences kept.
  shape.skin_joints.assign(nv * kMaxSkinInfluences, 0);
  shape.skin_weights.assign(nv * kMaxSkinInfluences, 0.0f);
  int ancestor[kSmplxNumJoints];
  for (int j = 0; j < kSmplxNumJoints; ++j) {
    ancestor[j] = BodyAncestor(model.parents, j);
  }
  for (size_t v = 0; v < nv; ++v) {
    std::array<double, kMuglNumJoints> folded{};
    double total = 0;
    for (int j = 0; j < kSmplxNumJoints; ++j) {
      const double w = model.weights[v * kSmplxNumJoints + j];
      folded[ancestor[j]] += w;
      total += w;
    }
    std::array<int, kMuglNumJoints> order;
    for (int j = 0; j < kMuglNumJoints; ++j) order[j] = j;
    std::stable_sort(order.begin(), order.end(),
                     [&](int a, int b) { return folded[a] > folded[b]; });
    int used = 0;
    double kept = 0;
    while (used < kMaxSkinInfluences && folded[order[used]] > 0) {
      kept += folded[order[used]];
      ++used;
    }
    if (used == 0) {  // no weight at all: rigid with the pelvis
      shape.skin_weights[v * kMaxSkinInfluences] = 1.0f;
      shape.max_influences_used = std::max(shape.max_influences_used, 1);
      continue;
    }
    double dropped = 0;
    for (int i = used; i < kMuglNumJoints; ++i) dropped += folded[order[i]];
    if (total > 0) {
      shape.dropped_weight_max =
          std::max(shape.dropped_weight_max, dropped / total);
    }
    // The largest takes what the others leave, so the floats sum to 1 as
    // closely as floats can (glTF validators check it).
    double rest = 0;
    for (int i = used; i-- > 0;) {
      const float w = i > 0 ? static_cast<float>(folded[order[i]] / kept)
                            : static_cast<float>(1.0 - rest);
      rest += w;
      shape.skin_joints[v * kMaxSkinInfluences + i] =
          static_cast<uint8_t>(order[i]);
      shape.skin_weights[v * kMaxSkinInfluences + i] = w;
    }
    shape.max_influences_used = std::max(shape.max_influences_used, used);
  }
  return shape;
}

void SkinBodyShape(const BodyShape& shape, const float* local_rotmats,
                   const float translation[3],
                   std::vector<float>* vertices_out) {
  // Global joint transforms [G | g], then each joint's skinning transform
  // x -> G (x - J) + g as [G | g - G J].
  double global[kMuglNumJoints][12];
  double skin[kMuglNumJoints][12];
  const std::vector<double>& rest = shape.rest_joints;
  for (int j = 0; j < kMuglNumJoints; ++j) {
    const float* r = local_rotmats + j * 9;
    const int parent = kMuglParents[j];
    double offset[3];
    for (int k = 0; k < 3; ++k) {
      offset[k] = rest[j * 3 + k] - (parent < 0 ? 0.0 : rest[parent * 3 + k]);
    }
    double* g = global[j];
    if (parent < 0) {
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) g[a * 4 + b] = r[a * 3 + b];
        g[a * 4 + 3] = offset[a];
      }
    } else {
      const double* p = global[parent];
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) {
          g[a * 4 + b] = p[a * 4 + 0] * r[0 * 3 + b] +
                         p[a * 4 + 1] * r[1 * 3 + b] +
                         p[a * 4 + 2] * r[2 * 3 + b];
        }
        g[a * 4 + 3] = p[a * 4 + 0] * offset[0] + p[a * 4 + 1] * offset[1] +
                       p[a * 4 + 2] * offset[2] + p[a * 4 + 3];
      }
    }
    double* s = skin[j];
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) s[a * 4 + b] = g[a * 4 + b];
      s[a * 4 + 3] = g[a * 4 + 3] - (g[a * 4 + 0] * rest[j * 3 + 0] +
                                     g[a * 4 + 1] * rest[j * 3 + 1] +
                                     g[a * 4 + 2] * rest[j * 3 + 2]);
    }
  }
  const size_t nv = shape.rest_vertices.size() / 3;
  vertices_out->resize(nv * 3);
  for (size_t v = 0; v < nv; ++v) {
    double m[12] = {0};
    for (int i = 0; i < kMaxSkinInfluences; ++i) {
      const double w = shape.skin_weights[v * kMaxSkinInfluences + i];
      if (w == 0) continue;
      const double* s = skin[shape.skin_joints[v * kMaxSkinInfluences + i]];
      for (int e = 0; e < 12; ++e) m[e] += w * s[e];
    }
    const float* x = shape.rest_vertices.data() + v * 3;
    for (int a = 0; a < 3; ++a) {
      (*vertices_out)[v * 3 + a] = static_cast<float>(
          m[a * 4 + 0] * x[0] + m[a * 4 + 1] * x[1] + m[a * 4 + 2] * x[2] +
          m[a * 4 + 3] + translation[a]);
    }
  }
}

}  // namespace mugl
