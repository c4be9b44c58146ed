#include "model/counter_rng.h"

#include <cmath>
#include <set>
#include <vector>

#include "gtest/gtest.h"

namespace mugl {
namespace {

// Known-answer vectors of Philox4x32-10 (Salmon et al., SC 2011).
TEST(Philox4x32Test, KnownAnswers) {
  EXPECT_EQ(Philox4x32({0, 0}, {0, 0, 0, 0}),
            (std::array<uint32_t, 4>{0x6627e8d5, 0xe169c58d, 0xbc57ac4c,
                                     0x9b00dbd8}));
  EXPECT_EQ(Philox4x32({0xffffffff, 0xffffffff},
                       {0xffffffff, 0xffffffff, 0xffffffff, 0xffffffff}),
            (std::array<uint32_t, 4>{0x408f276d, 0x41c83b0e, 0xa20bc7c6,
                                     0x6d5451fd}));
  EXPECT_EQ(Philox4x32({0xa4093822, 0x299f31d0},
                       {0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344}),
            (std::array<uint32_t, 4>{0xd16cfe09, 0x94fdcceb, 0x5001e420,
                                     0x24126ea1}));
}

TEST(CounterRngTest, StreamIsAFunctionOfSeedAndIndex) {
  CounterRng a(42, 7), b(42, 7), c(42, 8), d(43, 7);
  std::vector<uint32_t> va, vb, vc, vd;
  for (int i = 0; i < 100; ++i) {
    va.push_back(a.NextUint32());
    vb.push_back(b.NextUint32());
    vc.push_back(c.NextUint32());
    vd.push_back(d.NextUint32());
  }
  EXPECT_EQ(va, vb);
  EXPECT_NE(va, vc);
  EXPECT_NE(va, vd);
}

TEST(CounterRngTest, UniformIntCoversRangeEvenly) {
  CounterRng rng(1, 0);
  std::vector<int> counts(120, 0);
  const int draws = 120000;
  for (int i = 0; i < draws; ++i) {
    const uint32_t k = rng.UniformInt(120);
    ASSERT_LT(k, 120u);
    ++counts[k];
  }
  for (int c : counts) {
    EXPECT_GT(c, 800);
    EXPECT_LT(c, 1200);
  }
}

TEST(CounterRngTest, NormalHasUnitMoments) {
  CounterRng rng(99, 3);
  const int n = 200000;
  double sum = 0, sum_sq = 0;
  for (int i = 0; i < n; ++i) {
    const double x = rng.Normal();
    ASSERT_TRUE(std::isfinite(x));
    sum += x;
    sum_sq += x * x;
  }
  const double mean = sum / n;
  EXPECT_NEAR(mean, 0.0, 0.01);
  EXPECT_NEAR(sum_sq / n - mean * mean, 1.0, 0.01);
}

TEST(CounterRngTest, UniformOpenNeverHitsEnds) {
  CounterRng rng(5, 5);
  for (int i = 0; i < 100000; ++i) {
    const double u = rng.UniformOpen();
    ASSERT_GT(u, 0.0);
    ASSERT_LT(u, 1.0);
  }
}

}  // namespace
}  // namespace mugl
