#include "motion/rotation.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace mugl {

void Rot6dToRotmat(const float* x6, float* r9) {
  const float a1x = x6[0], a1y = x6[2], a1z = x6[4];
  const float a2x = x6[1], a2y = x6[3], a2z = x6[5];
  // Divide (not multiply by a reciprocal) to match F.normalize bit for bit as
  // closely as float allows.
  const float n1 =
      std::max(std::sqrt(a1x * a1x + a1y * a1y + a1z * a1z), kRot6dEps);
  const float b1x = a1x / n1, b1y = a1y / n1, b1z = a1z / n1;
  const float d = b1x * a2x + b1y * a2y + b1z * a2z;
  const float ux = a2x - d * b1x, uy = a2y - d * b1y, uz = a2z - d * b1z;
  const float n2 = std::max(std::sqrt(ux * ux + uy * uy + uz * uz), kRot6dEps);
  const float b2x = ux / n2, b2y = uy / n2, b2z = uz / n2;
  const float b3x = b1y * b2z - b1z * b2y;
  const float b3y = b1z * b2x - b1x * b2z;
  const float b3z = b1x * b2y - b1y * b2x;
  r9[0] = b1x;
  r9[1] = b2x;
  r9[2] = b3x;
  r9[3] = b1y;
  r9[4] = b2y;
  r9[5] = b3y;
  r9[6] = b1z;
  r9[7] = b2z;
  r9[8] = b3z;
}

void Rot6dToRotmatBatch(const float* x6, size_t count, float* r9) {
  for (size_t i = 0; i < count; ++i) Rot6dToRotmat(x6 + 6 * i, r9 + 9 * i);
}

void RotmatToRot6d(const float* r9, float* x6) {
  const float r00 = r9[0], r01 = r9[1], r10 = r9[3], r11 = r9[4], r20 = r9[6],
              r21 = r9[7];
  x6[0] = r00;
  x6[1] = r01;
  x6[2] = r10;
  x6[3] = r11;
  x6[4] = r20;
  x6[5] = r21;
}

void RotmatToQuaternion(const float* r9, float* wxyz) {
  const float r00 = r9[0], r01 = r9[1], r02 = r9[2];
  const float r10 = r9[3], r11 = r9[4], r12 = r9[5];
  const float r20 = r9[6], r21 = r9[7], r22 = r9[8];
  const float trace = r00 + r11 + r22;
  float w, x, y, z;
  // Shepperd: take the square root of the largest of 4w^2, 4x^2, 4y^2, 4z^2
  // (each 1 + a signed combination of the diagonal), the rest from the
  // off-diagonal sums and differences.
  if (trace >= r00 && trace >= r11 && trace >= r22) {
    const float s = 2.0f * std::sqrt(std::max(1.0f + trace, 0.0f));  // 4w
    w = 0.25f * s;
    x = (r21 - r12) / s;
    y = (r02 - r20) / s;
    z = (r10 - r01) / s;
  } else if (r00 >= r11 && r00 >= r22) {
    const float s = 2.0f * std::sqrt(std::max(1.0f + r00 - r11 - r22, 0.0f));
    w = (r21 - r12) / s;
    x = 0.25f * s;
    y = (r01 + r10) / s;
    z = (r02 + r20) / s;
  } else if (r11 >= r22) {
    const float s = 2.0f * std::sqrt(std::max(1.0f - r00 + r11 - r22, 0.0f));
    w = (r02 - r20) / s;
    x = (r01 + r10) / s;
    y = 0.25f * s;
    z = (r12 + r21) / s;
  } else {
    const float s = 2.0f * std::sqrt(std::max(1.0f - r00 - r11 + r22, 0.0f));
    w = (r10 - r01) / s;
    x = (r02 + r20) / s;
    y = (r12 + r21) / s;
    z = 0.25f * s;
  }
  // For a rotation matrix the chosen term is the largest of 4w^2, 4x^2, 4y^2,
  // 4z^2, which sum to 4, so s >= 2 and the divisions are safe; a garbage
  // (e.g. zero) matrix can still give s == 0, hence the guard below.
  const float norm = std::sqrt(w * w + x * x + y * y + z * z);
  if (!(norm > 0.0f) || !std::isfinite(norm)) {
    wxyz[0] = 1.0f;
    wxyz[1] = wxyz[2] = wxyz[3] = 0.0f;
    return;
  }
  const float scale = (w < 0.0f ? -1.0f : 1.0f) / norm;
  wxyz[0] = w * scale;
  wxyz[1] = x * scale;
  wxyz[2] = y * scale;
  wxyz[3] = z * scale;
}

void QuaternionToRotmat(const float* wxyz, float* r9) {
  const float w = wxyz[0], x = wxyz[1], y = wxyz[2], z = wxyz[3];
  const float n2 = w * w + x * x + y * y + z * z;
  if (!(n2 > 0.0f)) {
    for (int i = 0; i < 9; ++i) r9[i] = (i % 4 == 0) ? 1.0f : 0.0f;
    return;
  }
  const float s = 2.0f / n2;
  const float xx = s * x * x, yy = s * y * y, zz = s * z * z;
  const float xy = s * x * y, xz = s * x * z, yz = s * y * z;
  const float wx = s * w * x, wy = s * w * y, wz = s * w * z;
  r9[0] = 1.0f - (yy + zz);
  r9[1] = xy - wz;
  r9[2] = xz + wy;
  r9[3] = xy + wz;
  r9[4] = 1.0f - (xx + zz);
  r9[5] = yz - wx;
  r9[6] = xz - wy;
  r9[7] = yz + wx;
  r9[8] = 1.0f - (xx + yy);
}

void Slerp(const float* q0, const float* q1, float t, float* out) {
  const float a[4] = {q0[0], q0[1], q0[2], q0[3]};
  float b[4] = {q1[0], q1[1], q1[2], q1[3]};
  float dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
  if (dot < 0.0f) {  // q and -q are the same rotation: take the short arc.
    for (float& v : b) v = -v;
    dot = -dot;
  }
  float s0, s1;
  // Above this cosine (about 1.8 degrees between the quaternions, 3.6 between
  // the rotations) sin(theta) is too small to divide by accurately, and the arc
  // is so flat that nlerp is indistinguishable from slerp.
  constexpr float kNlerpCos = 0.9995f;
  if (dot > kNlerpCos) {
    s0 = 1.0f - t;
    s1 = t;
  } else {
    const float theta = std::acos(dot);
    const float inv_sin = 1.0f / std::sin(theta);
    s0 = std::sin((1.0f - t) * theta) * inv_sin;
    s1 = std::sin(t * theta) * inv_sin;
  }
  float r[4];
  float n2 = 0.0f;
  for (int i = 0; i < 4; ++i) {
    r[i] = s0 * a[i] + s1 * b[i];
    n2 += r[i] * r[i];
  }
  const float inv_norm = n2 > 0.0f ? 1.0f / std::sqrt(n2) : 0.0f;
  for (int i = 0; i < 4; ++i) out[i] = r[i] * inv_norm;
}

void MatMul3(const float* a, const float* b, float* out) {
  float r[9];
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      r[3 * i + j] =
          a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
    }
  }
  for (int i = 0; i < 9; ++i) out[i] = r[i];
}

void MatVec3(const float* m, const float* v, float* out) {
  const float x = v[0], y = v[1], z = v[2];
  out[0] = m[0] * x + m[1] * y + m[2] * z;
  out[1] = m[3] * x + m[4] * y + m[5] * z;
  out[2] = m[6] * x + m[7] * y + m[8] * z;
}

}  // namespace mugl
