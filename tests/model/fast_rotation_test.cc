// FastRot6dToRotmatBatch and FastRotmatToQuaternionBatch give
// motion/rotation.h's bytes, whatever the count (eight-joint steps and the
// scalar rest) and for degenerate inputs (zero, tiny and parallel vectors;
// each of Shepperd's four branches, ties between them, zero, NaN and infinite
// matrices).
#include "model/fast_rotation.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "gtest/gtest.h"
#include "motion/rotation.h"

namespace mugl {
namespace {

TEST(FastRotationTest, SameBytesAsRot6dToRotmatBatch) {
  std::mt19937 rng(17);
  std::normal_distribution<float> normal;
  for (size_t count : {1u, 7u, 8u, 9u, 24u, 50u}) {
    std::vector<float> x6(count * 6);
    for (float& v : x6) v = normal(rng);
    if (count >= 9) {
      for (int c = 0; c < 6; ++c) x6[c] = 0.0f;           // zero vectors
      for (int c = 0; c < 6; ++c) x6[6 + c] = 1e-8f * c;  // below eps
      for (int c = 0; c < 3; ++c) {                       // parallel pair
        x6[12 + 2 * c] = 0.5f * (c + 1);
        x6[12 + 2 * c + 1] = 1.5f * (c + 1);
      }
    }
    std::vector<float> want(count * 9), got(count * 9, -7.0f);
    Rot6dToRotmatBatch(x6.data(), count, want.data());
    FastRot6dToRotmatBatch(x6.data(), count, got.data());
    EXPECT_EQ(std::memcmp(want.data(), got.data(), want.size() * 4), 0)
        << "count " << count;
  }
}

// Rotations about random axes by random angles (every branch of Shepperd's
// method comes up: 180-degree turns about x, y and z pick the last three),
// then the awkward cases.
std::vector<float> Matrices(size_t count, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal;
  std::uniform_real_distribution<float> angle(0.0f, 6.2831853f);
  std::vector<float> r9(count * 9);
  for (size_t i = 0; i < count; ++i) {
    float q[4];
    if (i % 5 == 1) {  // 180 degrees about a coordinate axis, roughly
      q[0] = 1e-3f * normal(rng);
      for (int k = 0; k < 3; ++k)
        q[1 + k] = (k == int(i / 5 % 3)) ? 1.0f : 0.0f;
    } else {
      const float a = angle(rng);
      float axis[3] = {normal(rng), normal(rng), normal(rng)};
      const float n =
          std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
      q[0] = std::cos(a / 2);
      for (int k = 0; k < 3; ++k) q[1 + k] = std::sin(a / 2) * axis[k] / n;
    }
    QuaternionToRotmat(q, r9.data() + 9 * i);
  }
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  const std::vector<std::vector<float>> special = {
      {1, 0, 0, 0, 1, 0, 0, 0, 1},     // identity
      {0, 0, 0, 0, 0, 0, 0, 0, 0},     // zero: s == 0
      {-1, 0, 0, 0, -1, 0, 0, 0, 1},   // z branch
      {1, 0, 0, 0, 1, 0, 0, 0, 1.0f},  // trace ties every diagonal entry
      {0.5f, 0, 0, 0, 0.5f, 0, 0, 0, 0.5f},
      {nan, 0, 0, 0, 1, 0, 0, 0, 1},   // NaN
      {inf, 0, 0, 0, 1, 0, 0, 0, 1},   // infinite
      {-2, 0, 0, 0, -2, 0, 0, 0, -2},  // negative square-root argument
      {-0.0f, 0, 0, 0, -0.0f, 0, 0, 0, -1},
  };
  for (size_t i = 0; i < special.size() && 3 * i + 2 < count; ++i) {
    std::copy(special[i].begin(), special[i].end(),
              r9.begin() + 9 * (3 * i + 2));
  }
  return r9;
}

TEST(FastRotationTest, SameBytesAsRotmatToQuaternion) {
  for (size_t count : {1u, 7u, 8u, 9u, 24u, 48u, 301u}) {
    const std::vector<float> r9 = Matrices(count, count);
    std::vector<float> want(count * 4), got(count * 4, -7.0f);
    for (size_t i = 0; i < count; ++i) {
      RotmatToQuaternion(r9.data() + 9 * i, want.data() + 4 * i);
    }
    FastRotmatToQuaternionBatch(r9.data(), count, got.data());
    for (size_t i = 0; i < count * 4; ++i) {
      ASSERT_EQ(std::memcmp(&want[i], &got[i], sizeof(float)), 0)
          << "count " << count << ", matrix " << i / 4 << ", component "
          << i % 4 << ": " << got[i] << " against " << want[i];
    }
  }
}

}  // namespace
}  // namespace mugl
