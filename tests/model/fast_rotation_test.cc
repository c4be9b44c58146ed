// FastRot6dToRotmatBatch gives motion/rotation.h's bytes, whatever the count
// (eight-joint steps and the scalar rest) and for degenerate inputs (zero,
// tiny and parallel vectors).
#include "model/fast_rotation.h"

#include <cstring>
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

}  // namespace
}  // namespace mugl
