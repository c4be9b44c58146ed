#include "motion/timeline/timeline_blend.h"

#include <algorithm>

#include "motion/timeline/timeline_geometry.h"

namespace mugl {

float InertializedOffset(float x0, float v0, float t, float window) {
  if (window <= 0 || t >= window) return 0;
  const float T = window;
  // Zero initial acceleration (Bollo 2018): x(t) = A t^5 + B t^4 + C t^3 +
  // v0 t + x0 with x, x', x'' = 0 at t = T.
  const float T2 = T * T, T3 = T2 * T, T4 = T3 * T, T5 = T4 * T;
  const float A = -(6.0f * v0 * T + 12.0f * x0) / (2.0f * T5);
  const float B = (16.0f * v0 * T + 30.0f * x0) / (2.0f * T4);
  const float C = -(12.0f * v0 * T + 20.0f * x0) / (2.0f * T3);
  return (((A * t + B) * t + C) * t * t + v0) * t + x0;
}

SeamOffset ComputeSeamOffset(int num_joints, const float* prev_rot0,
                             const float* prev_rot1, const float* prev_trans0,
                             const float* prev_trans1, const float* next_rot0,
                             const float* next_rot1, const float* next_trans0,
                             const float* next_trans1,
                             bool have_previous_velocity,
                             bool have_next_velocity, float rotation_window,
                             float translation_window) {
  SeamOffset o;
  o.num_joints = num_joints;
  o.rotation_x0.assign(static_cast<size_t>(num_joints) * 3, 0.0f);
  o.rotation_v0.assign(static_cast<size_t>(num_joints) * 3, 0.0f);
  o.rotation_window = rotation_window;
  o.translation_window = translation_window;
  for (int j = 0; j < num_joints; ++j) {
    const float* a0 = prev_rot0 + 4 * j;
    const float* a1 = prev_rot1 + 4 * j;
    const float* b0 = next_rot0 + 4 * j;
    const float* b1 = next_rot1 + 4 * j;
    float inv[4], delta[4], omega_a[3] = {0, 0, 0}, extrapolated[4];
    std::copy(a1, a1 + 4, extrapolated);
    if (have_previous_velocity) {
      QuatConj(a0, inv);
      QuatMul(a1, inv, delta);  // a1 = delta * a0
      QuatLog(delta, omega_a);
      float step[4];
      QuatExp(omega_a, step);
      QuatMul(step, a1, extrapolated);
    }
    float b_inv[4], diff[4];
    QuatConj(b0, b_inv);
    QuatMul(extrapolated, b_inv, diff);  // extrapolated = diff * b0
    QuatLog(diff, &o.rotation_x0[3 * j]);
    float omega_b[3] = {0, 0, 0};
    if (have_next_velocity) {
      QuatMul(b1, b_inv, delta);
      QuatLog(delta, omega_b);
    }
    for (int k = 0; k < 3; ++k) {
      o.rotation_v0[3 * j + k] =
          have_previous_velocity ? omega_a[k] - omega_b[k] : 0.0f;
    }
  }
  for (int k = 0; k < 3; ++k) {
    const float va =
        have_previous_velocity ? prev_trans1[k] - prev_trans0[k] : 0.0f;
    const float vb =
        have_next_velocity ? next_trans1[k] - next_trans0[k] : 0.0f;
    o.translation_x0[k] = prev_trans1[k] + va - next_trans0[k];
    o.translation_v0[k] = have_previous_velocity ? va - vb : 0.0f;
  }
  return o;
}

void ApplySeamOffset(const SeamOffset& offset, int k, float* rotations,
                     float* translation) {
  const float t = static_cast<float>(k);
  if (t < offset.rotation_window) {
    for (int j = 0; j < offset.num_joints; ++j) {
      float v[3];
      for (int c = 0; c < 3; ++c) {
        v[c] = InertializedOffset(offset.rotation_x0[3 * j + c],
                                  offset.rotation_v0[3 * j + c], t,
                                  offset.rotation_window);
      }
      float q[4];
      QuatExp(v, q);
      QuatMul(q, rotations + 4 * j, rotations + 4 * j);
    }
  }
  if (t < offset.translation_window) {
    for (int c = 0; c < 3; ++c) {
      translation[c] +=
          InertializedOffset(offset.translation_x0[c], offset.translation_v0[c],
                             t, offset.translation_window);
    }
  }
}

bool SeamOffsetActive(const SeamOffset& offset, int k) {
  const float t = static_cast<float>(k);
  return t < offset.rotation_window || t < offset.translation_window;
}

}  // namespace mugl
