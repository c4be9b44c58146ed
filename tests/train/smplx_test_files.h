// Test helpers for the SMPL-X converter tests: .npz motion files written
// with the math of the SMPL-X export contract (docs/formats.md, "SMPL-X";
// the inverse of train/smplx_dataset.h), from camera-frame rotations and
// root positions, plus numpy string scalars ("<U") for mugl_metadata.
// Header-only; used by tests/train/smplx_*_test.cc.
#ifndef MUGL_TESTS_TRAIN_SMPLX_TEST_FILES_H_
#define MUGL_TESTS_TRAIN_SMPLX_TEST_FILES_H_

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/statusor.h"
#include "motion/npy.h"

namespace mugl::smplx_test {

using Mat3 = std::array<double, 9>;  // row-major

inline Mat3 Identity() { return {1, 0, 0, 0, 1, 0, 0, 0, 1}; }

inline Mat3 Mul(const Mat3& a, const Mat3& b) {
  Mat3 o{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) o[i * 3 + j] += a[i * 3 + k] * b[k * 3 + j];
  return o;
}

inline std::array<double, 3> Apply(const Mat3& m, const double* v) {
  return {m[0] * v[0] + m[1] * v[1] + m[2] * v[2],
          m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
          m[6] * v[0] + m[7] * v[1] + m[8] * v[2]};
}

// Rotation by `angle` about the unit `axis` (Rodrigues).
inline Mat3 AxisAngle(const std::array<double, 3>& axis, double angle) {
  const double c = std::cos(angle), s = std::sin(angle), C = 1 - c;
  const double x = axis[0], y = axis[1], z = axis[2];
  return {c + x * x * C,     x * y * C - z * s, x * z * C + y * s,
          y * x * C + z * s, c + y * y * C,     y * z * C - x * s,
          z * x * C - y * s, z * y * C + x * s, c + z * z * C};
}

// A rotation matrix as an axis-angle vector (angle in [0, pi]), through a
// quaternion (Shepperd), accurate near pi.
inline std::array<double, 3> ToAxisAngle(const Mat3& r) {
  double q[4];
  const double tr = r[0] + r[4] + r[8];
  if (tr > 0) {
    const double s = std::sqrt(tr + 1.0) * 2;
    q[0] = 0.25 * s;
    q[1] = (r[7] - r[5]) / s;
    q[2] = (r[2] - r[6]) / s;
    q[3] = (r[3] - r[1]) / s;
  } else if (r[0] > r[4] && r[0] > r[8]) {
    const double s = std::sqrt(1.0 + r[0] - r[4] - r[8]) * 2;
    q[0] = (r[7] - r[5]) / s;
    q[1] = 0.25 * s;
    q[2] = (r[1] + r[3]) / s;
    q[3] = (r[2] + r[6]) / s;
  } else if (r[4] > r[8]) {
    const double s = std::sqrt(1.0 + r[4] - r[0] - r[8]) * 2;
    q[0] = (r[2] - r[6]) / s;
    q[1] = (r[1] + r[3]) / s;
    q[2] = 0.25 * s;
    q[3] = (r[5] + r[7]) / s;
  } else {
    const double s = std::sqrt(1.0 + r[8] - r[0] - r[4]) * 2;
    q[0] = (r[3] - r[1]) / s;
    q[1] = (r[2] + r[6]) / s;
    q[2] = (r[5] + r[7]) / s;
    q[3] = 0.25 * s;
  }
  if (q[0] < 0)
    for (double& c : q) c = -c;
  const double n = std::sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (n < 1e-15) return {0, 0, 0};
  const double angle = 2 * std::atan2(n, q[0]);
  return {q[1] / n * angle, q[2] / n * angle, q[3] / n * angle};
}

// M of the contract: z-up files M = A F, (x, y, z) -> (x, z, -y); y-up M = F.
inline Mat3 WorldFromCamera(bool z_up) {
  if (z_up) return {1, 0, 0, 0, 0, 1, 0, -1, 0};
  return {1, 0, 0, 0, -1, 0, 0, 0, -1};
}

// A .npy numpy string scalar of dtype "<U<n>", as np.array(text).
inline std::string NpyStringScalar(const std::string& text) {
  return SerializeNpyUnicodeScalar(text);
}

inline std::string NpyDoubles(const std::vector<int64_t>& shape,
                              const std::vector<double>& v) {
  return SerializeNpy("<f8", shape, v.data(), v.size() * sizeof(double));
}

// One person of a motion in the model's camera frame: per frame 24 local
// rotations (the root's into the camera frame) and the root joint's camera
// position; the rest joints J.
struct CameraPerson {
  int frames = 0;
  std::vector<Mat3> rotations;              // frames x 24
  std::vector<std::array<double, 3>> root;  // frames: root joint, camera
  std::vector<double> rest = std::vector<double>(72, 0.0);
};

struct FileOptions {
  double fps = 7.5;
  bool z_up = true;
  bool with_rest_joints = true;
  bool with_metadata = true;       // our mugl_metadata (up, fps, centre...)
  bool with_camera_centre = true;  // in the metadata
  std::array<double, 3> camera_centre{};  // person 1's frame-0 root joint
  int person = 1;
  int poses_width = 165;
  std::string rate_key = "mocap_frame_rate";
  std::vector<double> betas = std::vector<double>(10, 0.0);
};

// The keys of a file, by the contract's math: W = M (p_cam - centre),
// root_orient = M R_0, body rotations unchanged, trans = W(root) - J_0.
inline std::vector<std::pair<std::string, std::string>> SmplxKeys(
    const CameraPerson& p, const FileOptions& o) {
  const Mat3 m = WorldFromCamera(o.z_up);
  std::vector<double> poses(static_cast<size_t>(p.frames) * o.poses_width, 0);
  std::vector<double> trans(static_cast<size_t>(p.frames) * 3);
  for (int t = 0; t < p.frames; ++t) {
    const int joints = std::min(24, o.poses_width / 3);
    for (int j = 0; j < joints; ++j) {
      Mat3 r = p.rotations[t * 24 + j];
      if (j == 0) r = Mul(m, r);
      const std::array<double, 3> aa = ToAxisAngle(r);
      for (int a = 0; a < 3; ++a) poses[t * o.poses_width + j * 3 + a] = aa[a];
    }
    double rel[3];
    for (int a = 0; a < 3; ++a) rel[a] = p.root[t][a] - o.camera_centre[a];
    const std::array<double, 3> w = Apply(m, rel);
    for (int a = 0; a < 3; ++a) trans[t * 3 + a] = w[a] - p.rest[a];
  }
  std::vector<std::pair<std::string, std::string>> keys;
  keys.push_back({"poses", NpyDoubles({p.frames, o.poses_width}, poses)});
  keys.push_back({"trans", NpyDoubles({p.frames, 3}, trans)});
  keys.push_back(
      {"betas", NpyDoubles({static_cast<int64_t>(o.betas.size())}, o.betas)});
  keys.push_back({o.rate_key, NpyDoubles({}, {o.fps})});
  keys.push_back({"surface_model_type", NpyStringScalar("smplx")});
  if (o.with_rest_joints) {
    keys.push_back({"mugl_rest_joints", NpyDoubles({24, 3}, p.rest)});
  }
  if (o.with_metadata) {
    std::string meta = "{\"schema\": \"mugl.smplx.v1\", \"up\": \"" +
                       std::string(o.z_up ? "z" : "y") +
                       "\", \"fps\": " + std::to_string(o.fps) +
                       ", \"num_frames\": " + std::to_string(p.frames) +
                       ", \"person\": " + std::to_string(o.person);
    if (o.with_camera_centre) {
      char buffer[200];
      std::snprintf(buffer, sizeof(buffer),
                    ", \"camera_centre\": [%.17g, %.17g, %.17g]",
                    o.camera_centre[0], o.camera_centre[1], o.camera_centre[2]);
      meta += buffer;
    }
    meta += "}";
    keys.push_back({"mugl_metadata", NpyStringScalar(meta)});
  }
  return keys;
}

inline std::string SmplxFileBytes(const CameraPerson& p, const FileOptions& o) {
  absl::StatusOr<std::string> bytes = SerializeNpz(SmplxKeys(p, o));
  return bytes.ok() ? *bytes : std::string();
}

}  // namespace mugl::smplx_test

#endif  // MUGL_TESTS_TRAIN_SMPLX_TEST_FILES_H_
