// The fast path's element-wise kernels (model/fast_math.h): each element is
// computed by the one scalar definition (swish(x) = x * FastSigmoid(x), the
// biases added first, in the header's order), whatever its place in the
// array and the array's length, with every kernel this CPU has (scalar,
// AVX2, AVX-512): the same bytes.
#include "model/fast_math.h"

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "model/cpu_features.h"

namespace mugl {
namespace {

float Swish(float x) { return x * FastSigmoid(x); }

// Normal values, large ones either side of the clamps, zeros of both signs.
std::vector<float> Inputs(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal(0.0f, 4.0f);
  const float special[] = {0.0f,   -0.0f,   87.5f,  -87.5f,
                           200.0f, -200.0f, 1e-30f, -1e-30f};
  std::vector<float> x(n);
  for (size_t i = 0; i < n; ++i) {
    x[i] = i % 11 == 3 ? special[(i / 11) % 8] : normal(rng);
  }
  return x;
}

::testing::AssertionResult SameBytes(const std::vector<float>& got,
                                     const std::vector<float>& want) {
  for (size_t i = 0; i < want.size(); ++i) {
    if (std::memcmp(&got[i], &want[i], sizeof(float)) != 0) {
      return ::testing::AssertionFailure()
             << "element " << i << " of " << want.size() << ": " << got[i]
             << " against " << want[i];
    }
  }
  return ::testing::AssertionSuccess();
}

class FastMathKernelTest : public ::testing::TestWithParam<VectorIsa> {
 protected:
  void SetUp() override { ASSERT_EQ(ActiveVectorIsa(), GetParam()); }
  // The kernel under test, for the test's lifetime.
  ScopedVectorIsaLimit limit_{GetParam()};
  // Every length up to 40 (each tail of 8 and 16 lanes), the rows the
  // decoder uses, and a long one.
  static std::vector<size_t> Lengths() {
    std::vector<size_t> lengths;
    for (size_t n = 1; n <= 40; ++n) lengths.push_back(n);
    for (size_t n : {84, 88, 704, 1001}) lengths.push_back(n);
    return lengths;
  }
};

TEST_P(FastMathKernelTest, BiasSwishIsTheScalarDefinition) {
  for (size_t n : Lengths()) {
    std::vector<float> x = Inputs(n, n);
    std::vector<float> want(n);
    for (size_t i = 0; i < n; ++i) want[i] = Swish(x[i] + 0.37f);
    BiasSwish(x.data(), n, 0.37f);
    ASSERT_TRUE(SameBytes(x, want)) << "n " << n;
  }
}

TEST_P(FastMathKernelTest, ResidualSwishIsTheScalarDefinition) {
  for (size_t n : Lengths()) {
    std::vector<float> y = Inputs(n, n + 100), s = Inputs(n, n + 200);
    std::vector<float> want(n);
    for (size_t i = 0; i < n; ++i) {
      want[i] = Swish(Swish(y[i] + -0.2f) + s[i] + 0.6f);
    }
    ResidualSwish(y.data(), s.data(), n, -0.2f, 0.6f);
    ASSERT_TRUE(SameBytes(y, want)) << "n " << n;
  }
}

TEST_P(FastMathKernelTest, ScalarResidualBlockIsTheScalarDefinition) {
  const float a1 = 0.9f, c1 = 0.1f, a2 = -1.3f, c2 = 0.25f, a3 = 0.7f,
              c3 = -0.05f;
  for (size_t n : Lengths()) {
    const std::vector<float> x = Inputs(n, n + 300);
    std::vector<float> want(n), got(n);
    for (size_t i = 0; i < n; ++i) {
      float y = Swish(std::fma(a1, x[i], c1));
      y = Swish(std::fma(a2, y, c2));
      want[i] = Swish(y + std::fma(a3, x[i], c3));
    }
    ScalarResidualBlock(x.data(), got.data(), n, a1, c1, a2, c2, a3, c3);
    ASSERT_TRUE(SameBytes(got, want)) << "n " << n;
  }
}

TEST_P(FastMathKernelTest, SigmoidArrayIsTheScalarDefinition) {
  for (size_t n : Lengths()) {
    const std::vector<float> x = Inputs(n, n + 400);
    std::vector<float> want(n), got(n);
    for (size_t i = 0; i < n; ++i) want[i] = FastSigmoid(x[i]);
    SigmoidArray(x.data(), got.data(), n);
    ASSERT_TRUE(SameBytes(got, want)) << "n " << n;
  }
}

TEST_P(FastMathKernelTest, AnElementDoesNotDependOnItsPlaceInTheArray) {
  const std::vector<float> x = Inputs(53, 7);
  std::vector<float> whole = x;
  BiasSwish(whole.data(), whole.size(), 0.5f);
  for (size_t start : {0, 1, 5, 16, 30}) {
    for (size_t n : {1, 3, 8, 17}) {
      if (start + n > x.size()) continue;
      std::vector<float> part(x.begin() + start, x.begin() + start + n);
      BiasSwish(part.data(), n, 0.5f);
      ASSERT_EQ(
          std::memcmp(part.data(), whole.data() + start, n * sizeof(float)), 0)
          << "elements " << start << ".." << start + n;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Kernels, FastMathKernelTest,
                         ::testing::ValuesIn(CpuVectorIsas()),
                         [](const ::testing::TestParamInfo<VectorIsa>& info) {
                           return std::string(VectorIsaName(info.param));
                         });

}  // namespace
}  // namespace mugl
