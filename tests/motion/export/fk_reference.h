// Forward kinematics written for the exporter tests from the documented
// convention (ARCHITECTURE.md, docs/formats.md), in double precision and
// sharing no code with model/ or client/: joint j's transform is its parent's
// times [R_j | o_j] with o_0 = J_0 and o_j = J_j - J_parent(j). Test-only;
// pure functions.
#ifndef MUGL_TESTS_MOTION_EXPORT_FK_REFERENCE_H_
#define MUGL_TESTS_MOTION_EXPORT_FK_REFERENCE_H_

#include <array>
#include <cmath>
#include <vector>

namespace mugl::testing {

using Mat3 = std::array<double, 9>;
using Vec3 = std::array<double, 3>;

inline Mat3 MatMul(const Mat3& a, const Mat3& b) {
  Mat3 out{};
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) {
      for (int j = 0; j < 3; ++j) out[i * 3 + k] += a[i * 3 + j] * b[j * 3 + k];
    }
  }
  return out;
}

inline Vec3 MatVec(const Mat3& m, const Vec3& v) {
  Vec3 out{};
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) out[i] += m[i * 3 + j] * v[j];
  }
  return out;
}

// Unit quaternion (w, x, y, z), normalised here, to a matrix.
inline Mat3 QuatToMat(double w, double x, double y, double z) {
  const double n = std::sqrt(w * w + x * x + y * y + z * z);
  w /= n;
  x /= n;
  y /= n;
  z /= n;
  return {1 - 2 * (y * y + z * z), 2 * (x * y - w * z),
          2 * (x * z + w * y),     2 * (x * y + w * z),
          1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
          2 * (x * z - w * y),     2 * (y * z + w * x),
          1 - 2 * (x * x + y * y)};
}

// Joint positions from rest joints, parents and local rotations (one per
// joint), plus a translation added to every joint.
inline std::vector<Vec3> ReferenceFk(const std::vector<Vec3>& rest,
                                     const std::vector<int>& parents,
                                     const std::vector<Mat3>& local,
                                     const Vec3& translation) {
  const size_t n = parents.size();
  std::vector<Mat3> global(n);
  std::vector<Vec3> position(n);
  for (size_t j = 0; j < n; ++j) {
    const int p = parents[j];
    if (p < 0) {
      global[j] = local[j];
      position[j] = rest[j];
      continue;
    }
    const Vec3 offset = {rest[j][0] - rest[p][0], rest[j][1] - rest[p][1],
                         rest[j][2] - rest[p][2]};
    global[j] = MatMul(global[p], local[j]);
    const Vec3 moved = MatVec(global[p], offset);
    for (int k = 0; k < 3; ++k) position[j][k] = position[p][k] + moved[k];
  }
  for (Vec3& v : position) {
    for (int k = 0; k < 3; ++k) v[k] += translation[k];
  }
  return position;
}

}  // namespace mugl::testing

#endif  // MUGL_TESTS_MOTION_EXPORT_FK_REFERENCE_H_
