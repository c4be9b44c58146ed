// MatMul's promise: every element of C is the fixed-order fma chain over k,
// whatever the product's shape, the element's place in it or the pointers'
// alignment, so a row or column computed alone has the same bytes as among
// others; and the same bytes from each kernel this CPU has (scalar, AVX2,
// AVX-512), every test below running once per kernel.
#include "model/fast_matmul.h"

#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "model/cpu_features.h"

namespace mugl {
namespace {

std::vector<float> Random(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal;
  std::vector<float> v(n);
  for (float& x : v) x = normal(rng);
  return v;
}

// The chain the header promises, element by element.
float Chain(int k, const float* a, int lda, const float* b, int ldb, int i,
            int j) {
  float acc = 0.0f;
  for (int p = 0; p < k; ++p) {
    acc = std::fma(a[i * lda + p], b[p * ldb + j], acc);
  }
  return acc;
}

class FastMatMulTest : public ::testing::TestWithParam<VectorIsa> {
 protected:
  void SetUp() override { ASSERT_EQ(ActiveVectorIsa(), GetParam()); }
  // The kernel under test, for the test's lifetime.
  ScopedVectorIsaLimit limit_{GetParam()};
};

TEST_P(FastMatMulTest, EveryElementIsTheFixedOrderChain) {
  for (int m : {1, 2, 5, 6, 7, 8, 9, 13, 17}) {
    for (int n : {1, 6, 8, 15, 16, 17, 31, 32, 33, 48, 88, 290}) {
      for (int k : {1, 4, 33, 88}) {
        const auto a = Random(size_t(m) * k, m * 7 + k);
        const auto b = Random(size_t(k) * n, n * 3 + k);
        std::vector<float> c(size_t(m) * n, -1.0f);
        MatMul(m, n, k, a.data(), k, b.data(), n, c.data(), n);
        for (int i = 0; i < m; ++i) {
          for (int j = 0; j < n; ++j) {
            const float want = Chain(k, a.data(), k, b.data(), n, i, j);
            ASSERT_EQ(std::memcmp(&c[i * n + j], &want, sizeof(float)), 0)
                << "m " << m << " n " << n << " k " << k << " at " << i << ", "
                << j;
          }
        }
      }
    }
  }
}

TEST_P(FastMatMulTest, ARowOrColumnBlockAloneHasTheSameBytes) {
  const int m = 23, n = 99, k = 37;
  const auto a = Random(size_t(m) * k, 1);
  const auto b = Random(size_t(k) * n, 2);
  std::vector<float> full(size_t(m) * n);
  MatMul(m, n, k, a.data(), k, b.data(), n, full.data(), n);
  // Rows [3, 4) and [5, 12), columns [1, 10) and [17, 99), from misaligned
  // copies of the operands and into a misaligned result.
  for (auto [r0, r1] : {std::pair{3, 4}, std::pair{5, 12}}) {
    for (auto [c0, c1] : {std::pair{1, 10}, std::pair{17, 99}}) {
      const int rows = r1 - r0, cols = c1 - c0;
      std::vector<float> a_copy(1 + size_t(rows) * k),
          b_copy(3 + size_t(k) * cols), part(1 + size_t(rows) * cols);
      for (int i = 0; i < rows; ++i) {
        std::memcpy(&a_copy[1 + i * k], &a[(r0 + i) * k], k * sizeof(float));
      }
      for (int p = 0; p < k; ++p) {
        std::memcpy(&b_copy[3 + p * cols], &b[p * n + c0],
                    cols * sizeof(float));
      }
      MatMul(rows, cols, k, &a_copy[1], k, &b_copy[3], cols, &part[1], cols);
      for (int i = 0; i < rows; ++i) {
        ASSERT_EQ(std::memcmp(&part[1 + i * cols], &full[(r0 + i) * n + c0],
                              cols * sizeof(float)),
                  0)
            << "rows " << r0 << ".." << r1 << ", columns " << c0 << ".." << c1;
      }
    }
  }
}

TEST_P(FastMatMulTest, MatchesADoubleProduct) {
  const int m = 9, n = 40, k = 352;
  const auto a = Random(size_t(m) * k, 5);
  const auto b = Random(size_t(k) * n, 6);
  std::vector<float> c(size_t(m) * n);
  MatMul(m, n, k, a.data(), k, b.data(), n, c.data(), n);
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < n; ++j) {
      double want = 0;
      for (int p = 0; p < k; ++p) want += double(a[i * k + p]) * b[p * n + j];
      EXPECT_NEAR(c[i * n + j], want, 1e-4 * std::sqrt(double(k)));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Kernels, FastMatMulTest,
                         ::testing::ValuesIn(CpuVectorIsas()),
                         [](const ::testing::TestParamInfo<VectorIsa>& info) {
                           return std::string(VectorIsaName(info.param));
                         });

}  // namespace
}  // namespace mugl
