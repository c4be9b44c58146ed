// The BVH export's Euler angles, checked against a Z-X-Y composition written
// here from the axis rotations.
#include "motion/export/euler.h"

#include <cmath>
#include <random>

#include "gtest/gtest.h"

namespace mugl {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Right-handed rotation by `degrees` about axis 0 (x), 1 (y) or 2 (z).
void AxisRotation(int axis, double degrees, double* r) {
  const double a = degrees * kPi / 180, c = std::cos(a), s = std::sin(a);
  for (int i = 0; i < 9; ++i) r[i] = 0;
  const int u = (axis + 1) % 3, v = (axis + 2) % 3;
  r[axis * 3 + axis] = 1;
  r[u * 3 + u] = c;
  r[u * 3 + v] = -s;
  r[v * 3 + u] = s;
  r[v * 3 + v] = c;
}

void Mul(const double* a, const double* b, double* out) {
  for (int i = 0; i < 3; ++i) {
    for (int k = 0; k < 3; ++k) {
      out[i * 3 + k] = 0;
      for (int j = 0; j < 3; ++j) out[i * 3 + k] += a[i * 3 + j] * b[j * 3 + k];
    }
  }
}

void ComposeZXY(const double* zxy, double* r) {
  double rz[9], rx[9], ry[9], zx[9];
  AxisRotation(2, zxy[0], rz);
  AxisRotation(0, zxy[1], rx);
  AxisRotation(1, zxy[2], ry);
  Mul(rz, rx, zx);
  Mul(zx, ry, r);
}

void ExpectSameMatrix(const double* a, const double* b, double tolerance) {
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(a[i], b[i], tolerance) << i;
}

TEST(EulerTest, RandomRotationsRoundTrip) {
  std::mt19937 rng(3);
  std::normal_distribution<float> normal;
  for (int n = 0; n < 2000; ++n) {
    const float q[4] = {normal(rng), normal(rng), normal(rng), normal(rng)};
    double r[9], zxy[3], back[9];
    QuaternionToRotmatF64(q, r);
    RotmatToEulerZXY(r, zxy);
    EXPECT_LE(std::abs(zxy[1]), 90.0);
    ComposeZXY(zxy, back);
    ExpectSameMatrix(r, back, 1e-12);
  }
}

TEST(EulerTest, KnownAnglesAndGimbalLock) {
  const double cases[][3] = {{0, 0, 0},     {30, 0, 0},    {0, 45, 0},
                             {0, 0, -60},   {10, 20, 30},  {-170, 80, 120},
                             {25, 90, 40},  {25, -90, 40}, {0, 90, 0},
                             {179, -90, -5}};
  for (const double* zxy : cases) {
    double r[9], got[3], back[9];
    ComposeZXY(zxy, r);
    RotmatToEulerZXY(r, got);
    ComposeZXY(got, back);
    ExpectSameMatrix(r, back, 1e-9);
    if (std::abs(zxy[1]) < 90) {
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(got[k], zxy[k], 1e-9);
    }
  }
}

TEST(EulerTest, QuaternionToMatrixNormalisesAndHandlesZero) {
  const float zero[4] = {0, 0, 0, 0};
  double r[9];
  QuaternionToRotmatF64(zero, r);
  const double identity[9] = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  ExpectSameMatrix(r, identity, 0);
  // 90 degrees about z, scaled by 3.
  const float q[4] = {3 * std::sqrt(0.5f), 0, 0, 3 * std::sqrt(0.5f)};
  QuaternionToRotmatF64(q, r);
  double want[9];
  AxisRotation(2, 90, want);
  ExpectSameMatrix(r, want, 1e-7);
}

}  // namespace
}  // namespace mugl
