#include "motion/rotation.h"

#include <cmath>
#include <random>
#include <vector>

#include "gtest/gtest.h"

namespace mugl {
namespace {

// A uniformly random unit quaternion with w >= 0.
void RandomQuaternion(std::mt19937& rng, float* q) {
  std::normal_distribution<float> normal;
  float n2 = 0.0f;
  do {
    n2 = 0.0f;
    for (int i = 0; i < 4; ++i) {
      q[i] = normal(rng);
      n2 += q[i] * q[i];
    }
  } while (n2 < 1e-4f);
  const float s = (q[0] < 0.0f ? -1.0f : 1.0f) / std::sqrt(n2);
  for (int i = 0; i < 4; ++i) q[i] *= s;
}

void RandomRotmat(std::mt19937& rng, float* r9) {
  float q[4];
  RandomQuaternion(rng, q);
  QuaternionToRotmat(q, r9);
}

float Det3(const float* r) {
  return r[0] * (r[4] * r[8] - r[5] * r[7]) -
         r[1] * (r[3] * r[8] - r[5] * r[6]) +
         r[2] * (r[3] * r[7] - r[4] * r[6]);
}

void ExpectOrthonormal(const float* r, float tol) {
  float rtr[9];
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      rtr[3 * i + j] = r[i] * r[j] + r[3 + i] * r[3 + j] + r[6 + i] * r[6 + j];
      EXPECT_NEAR(rtr[3 * i + j], i == j ? 1.0f : 0.0f, tol);
    }
  }
  EXPECT_NEAR(Det3(r), 1.0f, tol);
}

// Angle between two unit quaternions' rotations: the angle of conj(a) b, from
// atan2 (acos of the dot product is too inaccurate near 0 in float).
float RotationAngle(const float* a, const float* b) {
  const float w = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
  const float x = a[0] * b[1] - a[1] * b[0] - a[2] * b[3] + a[3] * b[2];
  const float y = a[0] * b[2] + a[1] * b[3] - a[2] * b[0] - a[3] * b[1];
  const float z = a[0] * b[3] - a[1] * b[2] + a[2] * b[1] - a[3] * b[0];
  return 2.0f * std::atan2(std::sqrt(x * x + y * y + z * z), std::fabs(w));
}

TEST(RotationTest, Rot6dRoundTripFromOrthonormalMatrix) {
  std::mt19937 rng(1);
  for (int n = 0; n < 1000; ++n) {
    float r[9], x6[6], r2[9], x6b[6];
    RandomRotmat(rng, r);
    RotmatToRot6d(r, x6);
    Rot6dToRotmat(x6, r2);
    for (int i = 0; i < 9; ++i) EXPECT_NEAR(r2[i], r[i], 1e-6f) << i;
    RotmatToRot6d(r2, x6b);
    for (int i = 0; i < 6; ++i) EXPECT_NEAR(x6b[i], x6[i], 1e-6f) << i;
  }
}

TEST(RotationTest, Rot6dLayout) {
  // Columns a1 = (x0, x2, x4), a2 = (x1, x3, x5): for already orthonormal
  // columns the matrix's first two columns are exactly those.
  const float x6[6] = {0, 1, 1, 0, 0, 0};  // a1 = y axis, a2 = x axis
  float r[9];
  Rot6dToRotmat(x6, r);
  const float want[9] = {0, 1, 0, 1, 0, 0, 0, 0, -1};
  for (int i = 0; i < 9; ++i) EXPECT_FLOAT_EQ(r[i], want[i]) << i;
}

TEST(RotationTest, Rot6dRandomInputsGiveRotations) {
  std::mt19937 rng(2);
  std::normal_distribution<float> normal(0.0f, 3.0f);
  for (int n = 0; n < 1000; ++n) {
    float x6[6], r[9];
    for (float& v : x6) v = normal(rng);
    Rot6dToRotmat(x6, r);
    ExpectOrthonormal(r, 1e-5f);
  }
}

TEST(RotationTest, Rot6dDegenerateInputsAreFinite) {
  const float cases[][6] = {
      {0, 0, 0, 0, 0, 0},      // all zero
      {1, 2, 0, 0, 0, 0},      // a2 parallel to a1
      {0, 1, 0, 0, 0, 0},      // a1 zero
      {1e-9f, 0, 0, 0, 0, 0},  // a1 below eps
  };
  for (const auto& x6 : cases) {
    float r[9];
    Rot6dToRotmat(x6, r);
    for (int i = 0; i < 9; ++i) EXPECT_TRUE(std::isfinite(r[i])) << i;
  }
}

TEST(RotationTest, Rot6dBatchMatchesSingle) {
  std::mt19937 rng(3);
  std::normal_distribution<float> normal;
  std::vector<float> x6(6 * 17), r(9 * 17);
  for (float& v : x6) v = normal(rng);
  Rot6dToRotmatBatch(x6.data(), 17, r.data());
  for (int n = 0; n < 17; ++n) {
    float one[9];
    Rot6dToRotmat(&x6[6 * n], one);
    for (int i = 0; i < 9; ++i) EXPECT_EQ(r[9 * n + i], one[i]);
  }
}

TEST(RotationTest, QuaternionMatrixRoundTrips) {
  std::mt19937 rng(4);
  for (int n = 0; n < 1000; ++n) {
    float q[4], r[9], q2[4], r2[9];
    RandomQuaternion(rng, q);
    QuaternionToRotmat(q, r);
    ExpectOrthonormal(r, 1e-5f);
    RotmatToQuaternion(r, q2);
    EXPECT_GE(q2[0], 0.0f);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(q2[i], q[i], 2e-6f) << i;
    QuaternionToRotmat(q2, r2);
    for (int i = 0; i < 9; ++i) EXPECT_NEAR(r2[i], r[i], 2e-6f) << i;
  }
}

TEST(RotationTest, QuaternionFromMatrixNear180Degrees) {
  // Rotations by pi (w = 0) about each axis and about a generic axis: the
  // branches other than the trace one.
  const float s = 1.0f / std::sqrt(3.0f);
  const float axes[][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {s, -s, s}};
  for (const auto& axis : axes) {
    for (float angle : {3.14159265f, 3.1f, 2.9f}) {
      const float q[4] = {std::cos(angle / 2), axis[0] * std::sin(angle / 2),
                          axis[1] * std::sin(angle / 2),
                          axis[2] * std::sin(angle / 2)};
      float r[9], q2[4];
      QuaternionToRotmat(q, r);
      RotmatToQuaternion(r, q2);
      EXPECT_LT(RotationAngle(q, q2), 1e-5f);
      for (int i = 0; i < 4; ++i)
        EXPECT_NEAR(std::fabs(q2[i]), std::fabs(q[i]), 1e-5f);
    }
  }
}

TEST(RotationTest, QuaternionIdentityAndZero) {
  float r[9], q[4];
  const float identity_q[4] = {1, 0, 0, 0};
  QuaternionToRotmat(identity_q, r);
  for (int i = 0; i < 9; ++i) EXPECT_EQ(r[i], i % 4 == 0 ? 1.0f : 0.0f);
  RotmatToQuaternion(r, q);
  EXPECT_EQ(q[0], 1.0f);
  EXPECT_EQ(q[1], 0.0f);
  const float zero_q[4] = {0, 0, 0, 0};
  QuaternionToRotmat(zero_q, r);
  for (int i = 0; i < 9; ++i) EXPECT_EQ(r[i], i % 4 == 0 ? 1.0f : 0.0f);
  const float zero_r[9] = {};
  RotmatToQuaternion(zero_r, q);
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(std::isfinite(q[i]));
}

TEST(RotationTest, SlerpEndpointsAndMidpoint) {
  std::mt19937 rng(5);
  for (int n = 0; n < 200; ++n) {
    float a[4], b[4], out[4];
    RandomQuaternion(rng, a);
    RandomQuaternion(rng, b);
    const float angle = RotationAngle(a, b);
    Slerp(a, b, 0.0f, out);
    EXPECT_LT(RotationAngle(out, a), 1e-5f);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(out[i], a[i], 1e-6f);
    Slerp(a, b, 1.0f, out);
    EXPECT_LT(RotationAngle(out, b), 1e-5f);
    const float sign = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3] < 0
                           ? -1.0f
                           : 1.0f;
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(out[i], sign * b[i], 1e-6f);
    Slerp(a, b, 0.5f, out);
    EXPECT_NEAR(std::sqrt(out[0] * out[0] + out[1] * out[1] + out[2] * out[2] +
                          out[3] * out[3]),
                1.0f, 1e-6f);
    EXPECT_NEAR(RotationAngle(a, out), angle / 2, 1e-5f);
    EXPECT_NEAR(RotationAngle(out, b), angle / 2, 1e-5f);
    Slerp(a, b, 0.25f, out);
    EXPECT_NEAR(RotationAngle(a, out), angle / 4, 1e-5f);
  }
}

TEST(RotationTest, SlerpTakesShortestPathAndHandlesParallel) {
  // 90 degrees about z, and the same rotation with the opposite sign.
  const float c = std::cos(0.25f * 3.14159265f),
              s = std::sin(0.25f * 3.14159265f);
  const float a[4] = {1, 0, 0, 0};
  const float b[4] = {-c, 0, 0, -s};
  float out[4];
  Slerp(a, b, 0.5f, out);
  const float want[4] = {std::cos(0.125f * 3.14159265f), 0, 0,
                         std::sin(0.125f * 3.14159265f)};
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(out[i], want[i], 1e-6f);
  // Nearly parallel: nlerp fallback, still unit and in between.
  const float e[4] = {std::cos(1e-4f), std::sin(1e-4f), 0, 0};
  Slerp(a, e, 0.5f, out);
  EXPECT_NEAR(out[0], std::cos(0.5e-4f), 1e-6f);
  EXPECT_NEAR(out[1], std::sin(0.5e-4f), 1e-7f);
  // Identical inputs.
  Slerp(a, a, 0.3f, out);
  EXPECT_EQ(out[0], 1.0f);
  // Aliasing the output with an input.
  float q[4] = {1, 0, 0, 0};
  Slerp(q, want, 1.0f, q);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(q[i], want[i], 1e-6f);
}

TEST(RotationTest, MatMul3AndAliasing) {
  std::mt19937 rng(6);
  float a[9], b[9], ab[9];
  RandomRotmat(rng, a);
  RandomRotmat(rng, b);
  MatMul3(a, b, ab);
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      float want = 0;
      for (int k = 0; k < 3; ++k) want += a[3 * i + k] * b[3 * k + j];
      EXPECT_NEAR(ab[3 * i + j], want, 1e-6f);
    }
  }
  // Quaternion product agrees with the matrix product.
  float qa[4], qb[4], qab[4], rab[9];
  RotmatToQuaternion(a, qa);
  RotmatToQuaternion(b, qb);
  qab[0] = qa[0] * qb[0] - qa[1] * qb[1] - qa[2] * qb[2] - qa[3] * qb[3];
  qab[1] = qa[0] * qb[1] + qa[1] * qb[0] + qa[2] * qb[3] - qa[3] * qb[2];
  qab[2] = qa[0] * qb[2] - qa[1] * qb[3] + qa[2] * qb[0] + qa[3] * qb[1];
  qab[3] = qa[0] * qb[3] + qa[1] * qb[2] - qa[2] * qb[1] + qa[3] * qb[0];
  QuaternionToRotmat(qab, rab);
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(rab[i], ab[i], 1e-5f);
  float c[9];
  std::copy(a, a + 9, c);
  MatMul3(c, b, c);
  for (int i = 0; i < 9; ++i) EXPECT_EQ(c[i], ab[i]);
  std::copy(b, b + 9, c);
  MatMul3(a, c, c);
  for (int i = 0; i < 9; ++i) EXPECT_EQ(c[i], ab[i]);
}

}  // namespace
}  // namespace mugl
