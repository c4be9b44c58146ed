#include "motion/timeline/timeline_geometry.h"

#include <cmath>

namespace mugl {

void QuatMul(const float* a, const float* b, float* out) {
  const float w = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
  const float x = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
  const float y = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
  const float z = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
  out[0] = w;
  out[1] = x;
  out[2] = y;
  out[3] = z;
}

void QuatConj(const float* q, float* out) {
  out[0] = q[0];
  out[1] = -q[1];
  out[2] = -q[2];
  out[3] = -q[3];
}

void QuatLog(const float* q, float* v3) {
  float w = q[0], x = q[1], y = q[2], z = q[3];
  if (w < 0) {
    w = -w;
    x = -x;
    y = -y;
    z = -z;
  }
  const float s = std::sqrt(x * x + y * y + z * z);
  if (s < 1e-7f) {
    // angle ~ 2 s: v ~ 2 (x, y, z) / w.
    const float k = w > 0 ? 2.0f / w : 0.0f;
    v3[0] = k * x;
    v3[1] = k * y;
    v3[2] = k * z;
    return;
  }
  const float angle = 2.0f * std::atan2(s, w);
  const float k = angle / s;
  v3[0] = k * x;
  v3[1] = k * y;
  v3[2] = k * z;
}

void QuatExp(const float* v3, float* q) {
  const float angle = std::sqrt(v3[0] * v3[0] + v3[1] * v3[1] + v3[2] * v3[2]);
  if (angle < 1e-7f) {
    const float n = std::sqrt(1.0f + 0.25f * angle * angle);
    q[0] = 1.0f / n;
    q[1] = 0.5f * v3[0] / n;
    q[2] = 0.5f * v3[1] / n;
    q[3] = 0.5f * v3[2] / n;
    return;
  }
  const float k = std::sin(0.5f * angle) / angle;
  q[0] = std::cos(0.5f * angle);
  q[1] = k * v3[0];
  q[2] = k * v3[1];
  q[3] = k * v3[2];
}

void YawQuat(float angle, float* q) {
  q[0] = std::cos(0.5f * angle);
  q[1] = 0;
  q[2] = std::sin(0.5f * angle);
  q[3] = 0;
}

float WrapAngle(float angle) {
  constexpr float kPi = 3.14159265358979f;
  float a = std::fmod(angle + kPi, 2.0f * kPi);
  if (a <= 0) a += 2.0f * kPi;
  return a - kPi;
}

void PlacePoint(const Placement& placement, const float* p, float* out) {
  const float c = std::cos(placement.yaw), s = std::sin(placement.yaw);
  const float dx = p[0] - placement.pivot[0];
  const float dy = p[1] - placement.pivot[1];
  const float dz = p[2] - placement.pivot[2];
  out[0] = c * dx + s * dz + placement.pivot[0] + placement.shift[0];
  out[1] = dy + placement.pivot[1] + placement.shift[1];
  out[2] = -s * dx + c * dz + placement.pivot[2] + placement.shift[2];
}

void PlaceTranslation(const Placement& placement, const float* rest_root,
                      const float* t, float* out) {
  const float root[3] = {rest_root[0] + t[0], rest_root[1] + t[1],
                         rest_root[2] + t[2]};
  float placed[3];
  PlacePoint(placement, root, placed);
  for (int k = 0; k < 3; ++k) out[k] = placed[k] - rest_root[k];
}

void PlaceRootRotation(const Placement& placement, const float* q, float* out) {
  float yaw[4];
  YawQuat(placement.yaw, yaw);
  QuatMul(yaw, q, out);
}

float HeadingOfJoints(const float* joints) {
  const float x = joints[1 * 3 + 0] - joints[2 * 3 + 0];
  const float z = joints[1 * 3 + 2] - joints[2 * 3 + 2];
  if (x * x + z * z < 1e-12f) return 0;
  return std::atan2(z, x);
}

}  // namespace mugl
