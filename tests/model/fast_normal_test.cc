// The latents' Box-Muller normals (model/fast_normal.h): the log, sin and
// cos within 1 ulp of the true values (long double references), the same
// bytes from every kernel this CPU has (scalar, AVX2, AVX-512) and every
// block length, CounterRng::Normals equal to successive Normal() calls, and
// the float latents the same as with glibc's log and sincos, which the
// kernels replaced, in all but very rare last-bit cases.
#include "model/fast_normal.h"

#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "model/counter_rng.h"
#include "model/cpu_features.h"

namespace mugl {
namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;

// Uniforms as the latents draw them, plus the ends of their range and the
// log's reduction boundaries.
std::vector<double> Uniforms(size_t n, uint64_t seed) {
  CounterRng rng(seed, 0);
  std::vector<double> u = {0.5 / 9007199254740992.0,        // the smallest
                           1.0 - 0.5 / 9007199254740992.0,  // the largest
                           0.5,
                           0.25,
                           0.70710678118654752,
                           0.70710678118654746,
                           0.35355339059327379,
                           0.999999,
                           1e-10};
  while (u.size() < n) u.push_back(rng.UniformOpen());
  return u;
}

// |got - want| in units of the last place of the double nearest `want`.
double UlpError(double got, long double want) {
  const double nearest = static_cast<double>(want);
  const double ulp = std::nextafter(std::fabs(nearest),
                                    std::numeric_limits<double>::infinity()) -
                     std::fabs(nearest);
  return static_cast<double>(std::fabs(static_cast<long double>(got) - want) /
                             ulp);
}

class FastNormalKernelTest : public ::testing::TestWithParam<VectorIsa> {
 protected:
  void SetUp() override { ASSERT_EQ(ActiveVectorIsa(), GetParam()); }
  ScopedVectorIsaLimit limit_{GetParam()};
};

TEST_P(FastNormalKernelTest, LogIsWithinOneUlp) {
  const std::vector<double> x = Uniforms(200000, 1);
  std::vector<double> got(x.size());
  LogBatch(x.data(), static_cast<int>(x.size()), got.data());
  double worst = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    const double error =
        UlpError(got[i], std::log(static_cast<long double>(x[i])));
    ASSERT_LT(error, 1.0) << "log(" << x[i] << ") = " << got[i];
    worst = std::max(worst, error);
  }
  RecordProperty("worst_ulp", std::to_string(worst));
}

TEST_P(FastNormalKernelTest, SinAndCosAreWithinOneUlp) {
  std::vector<double> angle;
  for (double u : Uniforms(200000, 2)) angle.push_back(kTwoPi * u);
  // Near the multiples of pi/4 and pi/2, and the ends.
  for (int k = 0; k <= 8; ++k) {
    const double a = k * 0.78539816339744830962;
    for (double d : {-1e-12, 0.0, 1e-12}) {
      if (a + d >= 0 && a + d <= kTwoPi) angle.push_back(a + d);
    }
  }
  angle.push_back(0.0);
  angle.push_back(kTwoPi);
  std::vector<double> s(angle.size()), c(angle.size());
  SinCosBatch(angle.data(), static_cast<int>(angle.size()), s.data(), c.data());
  for (size_t i = 0; i < angle.size(); ++i) {
    const long double a = angle[i];
    ASSERT_LT(UlpError(s[i], std::sin(a)), 1.0) << "sin(" << angle[i] << ")";
    ASSERT_LT(UlpError(c[i], std::cos(a)), 1.0) << "cos(" << angle[i] << ")";
  }
}

TEST_P(FastNormalKernelTest, EveryKernelAndLengthGivesTheScalarBytes) {
  const std::vector<double> u1 = Uniforms(1000, 3), u2 = Uniforms(1000, 4);
  std::vector<double> want(2 * u1.size());
  {
    ScopedVectorIsaLimit scalar(VectorIsa::kScalar);
    BoxMullerBatch(u1.data(), u2.data(), static_cast<int>(u1.size()),
                   want.data());
  }
  // Every block tail (1 to 17 pairs), at every offset into the inputs.
  for (int pairs = 1; pairs <= 17; ++pairs) {
    for (int offset = 0; offset < 9; ++offset) {
      std::vector<double> got(2 * pairs);
      BoxMullerBatch(u1.data() + offset, u2.data() + offset, pairs, got.data());
      ASSERT_EQ(std::memcmp(got.data(), want.data() + 2 * offset,
                            got.size() * sizeof(double)),
                0)
          << pairs << " pairs at offset " << offset;
    }
  }
  std::vector<double> all(want.size());
  BoxMullerBatch(u1.data(), u2.data(), static_cast<int>(u1.size()), all.data());
  EXPECT_EQ(std::memcmp(all.data(), want.data(), all.size() * sizeof(double)),
            0);
}

INSTANTIATE_TEST_SUITE_P(Kernels, FastNormalKernelTest,
                         ::testing::ValuesIn(CpuVectorIsas()),
                         [](const ::testing::TestParamInfo<VectorIsa>& info) {
                           return std::string(VectorIsaName(info.param));
                         });

TEST(CounterRngNormalsTest, EqualSuccessiveNormalCalls) {
  for (int n : {0, 1, 2, 3, 7, 64, 127, 128, 129, 352, 353}) {
    CounterRng one_by_one(42, 7), batched(42, 7);
    std::vector<double> want(n), got(n);
    for (int i = 0; i < n; ++i) want[i] = one_by_one.Normal();
    batched.Normals(n, got.data());
    // Element by element, bit for bit (memcmp may not be given the null
    // data() of an empty vector).
    for (int i = 0; i < n; ++i) {
      ASSERT_EQ(std::memcmp(&got[i], &want[i], sizeof(double)), 0)
          << "normal " << i << " of " << n;
    }
    // The same state after (the spare sine of an odd n included).
    EXPECT_EQ(batched.Normal(), one_by_one.Normal()) << n;
    EXPECT_EQ(batched.NextUint32(), one_by_one.NextUint32()) << n;
  }
  // A spare left by Normal() is the first of the next batch.
  CounterRng a(9, 1), b(9, 1);
  std::vector<double> want = {a.Normal(), a.Normal(), a.Normal(), a.Normal()};
  double first = b.Normal(), rest[3];
  b.Normals(3, rest);
  EXPECT_EQ(first, want[0]);
  EXPECT_EQ(std::memcmp(rest, want.data() + 1, sizeof(rest)), 0);
}

// The float latents against those of glibc's log and sincos (the formula
// CounterRng::Normal used before): the doubles may differ in their last
// bits, which the rounding to float hides in all but very rare cases (about
// one value in 10^8 is expected to round the other way); none may differ by
// more than one float ulp.
TEST(CounterRngNormalsTest, FloatLatentsMatchGlibcTranscendentals) {
  constexpr int kStreams = 2000, kNormals = 352;
  int float_differences = 0, double_differences = 0;
  for (int index = 0; index < kStreams; ++index) {
    CounterRng ours(1234, index), theirs(1234, index);
    double got[kNormals];
    ours.Normals(kNormals, got);
    for (int j = 0; j < kNormals; j += 2) {
      const double u1 = theirs.UniformOpen(), u2 = theirs.UniformOpen();
      const double radius = std::sqrt(-2.0 * std::log(u1));
      const double angle = kTwoPi * u2;
      const double want[2] = {radius * std::cos(angle),
                              radius * std::sin(angle)};
      for (int k = 0; k < 2; ++k) {
        const float f = static_cast<float>(got[j + k]);
        const float g = static_cast<float>(want[k]);
        double_differences += got[j + k] != want[k];
        if (f != g) {
          ++float_differences;
          EXPECT_EQ(std::nextafter(f, g), g) << "more than one float ulp";
        }
      }
    }
  }
  RecordProperty("double_differences", double_differences);
  RecordProperty("float_differences", float_differences);
  EXPECT_LE(float_differences, 2) << "of " << kStreams * kNormals;
}

}  // namespace
}  // namespace mugl
