#include "model/fast_matmul.h"

#include <cmath>

#include "model/cpu_features.h"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define MUGL_MATMUL_X86 1
#endif

namespace mugl {
namespace {

// The reference order, one element at a time.
void MatMulScalar(int m, int n, int k, const float* a, int lda, const float* b,
                  int ldb, float* c, int ldc) {
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < n; ++j) {
      float acc = 0.0f;
      for (int p = 0; p < k; ++p) {
        acc = std::fma(a[static_cast<long>(i) * lda + p],
                       b[static_cast<long>(p) * ldb + j], acc);
      }
      c[static_cast<long>(i) * ldc + j] = acc;
    }
  }
}

#ifdef MUGL_MATMUL_X86
#define MUGL_AVX2 __attribute__((target("avx2,fma")))

// Rows [0, R) of C, columns [j, j + 8 V), V = 1 or 2: R x V accumulators of
// 8 lanes, named one by one so that they stay in registers (GCC keeps an
// array of them in memory, storing every one at every step).
template <int R, int V>
MUGL_AVX2 inline void Tile(int k, const float* a, int lda, const float* b,
                           int ldb, float* c, int ldc) {
  static_assert(R >= 1 && R <= 6 && (V == 1 || V == 2), "tile shape");
  __m256 c00 = _mm256_setzero_ps(), c01 = c00, c10 = c00, c11 = c00, c20 = c00,
         c21 = c00, c30 = c00, c31 = c00, c40 = c00, c41 = c00, c50 = c00,
         c51 = c00;
  // Rows past R are never read; their pointers stay on row 0.
  const float* a0 = a;
  const float* a1 = a + (R > 1 ? 1 : 0) * static_cast<long>(lda);
  const float* a2 = a + (R > 2 ? 2 : 0) * static_cast<long>(lda);
  const float* a3 = a + (R > 3 ? 3 : 0) * static_cast<long>(lda);
  const float* a4 = a + (R > 4 ? 4 : 0) * static_cast<long>(lda);
  const float* a5 = a + (R > 5 ? 5 : 0) * static_cast<long>(lda);
  for (int p = 0; p < k; ++p) {
    const float* bp = b + static_cast<long>(p) * ldb;
    const __m256 b0 = _mm256_loadu_ps(bp);
    const __m256 b1 = V == 2 ? _mm256_loadu_ps(bp + 8) : b0;
#define MUGL_TILE_ROW(r)                                              \
  if constexpr (R > r) {                                              \
    const __m256 ar = _mm256_broadcast_ss(a##r + p);                  \
    c##r##0 = _mm256_fmadd_ps(ar, b0, c##r##0);                       \
    if constexpr (V == 2) c##r##1 = _mm256_fmadd_ps(ar, b1, c##r##1); \
  }
    MUGL_TILE_ROW(0)
    MUGL_TILE_ROW(1)
    MUGL_TILE_ROW(2)
    MUGL_TILE_ROW(3)
    MUGL_TILE_ROW(4)
    MUGL_TILE_ROW(5)
#undef MUGL_TILE_ROW
  }
#define MUGL_STORE_ROW(r)                                            \
  if constexpr (R > r) {                                             \
    _mm256_storeu_ps(c + r * static_cast<long>(ldc), c##r##0);       \
    if constexpr (V == 2) {                                          \
      _mm256_storeu_ps(c + r * static_cast<long>(ldc) + 8, c##r##1); \
    }                                                                \
  }
  MUGL_STORE_ROW(0)
  MUGL_STORE_ROW(1)
  MUGL_STORE_ROW(2)
  MUGL_STORE_ROW(3)
  MUGL_STORE_ROW(4)
  MUGL_STORE_ROW(5)
#undef MUGL_STORE_ROW
}

// Rows [0, R) of C, the last `width` < 8 columns (masked loads and stores;
// each lane the same chain as a full tile's).
template <int R>
MUGL_AVX2 inline void MaskedTile(int k, int width, const float* a, int lda,
                                 const float* b, int ldb, float* c, int ldc) {
  const __m256i lanes = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
  const __m256i mask = _mm256_cmpgt_epi32(_mm256_set1_epi32(width), lanes);
  __m256 acc[R];
  for (int r = 0; r < R; ++r) acc[r] = _mm256_setzero_ps();
  for (int p = 0; p < k; ++p) {
    const __m256 bv = _mm256_maskload_ps(b + static_cast<long>(p) * ldb, mask);
    for (int r = 0; r < R; ++r) {
      const __m256 ar = _mm256_broadcast_ss(a + static_cast<long>(r) * lda + p);
      acc[r] = _mm256_fmadd_ps(ar, bv, acc[r]);
    }
  }
  for (int r = 0; r < R; ++r) {
    _mm256_maskstore_ps(c + static_cast<long>(r) * ldc, mask, acc[r]);
  }
}

// R rows of C, all n columns: tiles of 16, then 8, then the masked rest.
template <int R>
MUGL_AVX2 void RowBlock(int n, int k, const float* a, int lda, const float* b,
                        int ldb, float* c, int ldc) {
  int j = 0;
  for (; j + 16 <= n; j += 16) Tile<R, 2>(k, a, lda, b + j, ldb, c + j, ldc);
  for (; j + 8 <= n; j += 8) Tile<R, 1>(k, a, lda, b + j, ldb, c + j, ldc);
  if (j < n) MaskedTile<R>(k, n - j, a, lda, b + j, ldb, c + j, ldc);
}

MUGL_AVX2 void MatMulAvx2(int m, int n, int k, const float* a, int lda,
                          const float* b, int ldb, float* c, int ldc) {
  constexpr int kRows = 6;  // 6 x 2 accumulators + 2 B vectors + 1 A
  int i = 0;
  for (; i + kRows <= m; i += kRows) {
    RowBlock<kRows>(n, k, a + static_cast<long>(i) * lda, lda, b, ldb,
                    c + static_cast<long>(i) * ldc, ldc);
  }
  const float* ai = a + static_cast<long>(i) * lda;
  float* ci = c + static_cast<long>(i) * ldc;
  switch (m - i) {
    case 5:
      RowBlock<5>(n, k, ai, lda, b, ldb, ci, ldc);
      break;
    case 4:
      RowBlock<4>(n, k, ai, lda, b, ldb, ci, ldc);
      break;
    case 3:
      RowBlock<3>(n, k, ai, lda, b, ldb, ci, ldc);
      break;
    case 2:
      RowBlock<2>(n, k, ai, lda, b, ldb, ci, ldc);
      break;
    case 1:
      RowBlock<1>(n, k, ai, lda, b, ldb, ci, ldc);
      break;
    default:
      break;
  }
}

#endif

}  // namespace

bool MatMulUsesAvx2() {
#ifdef MUGL_MATMUL_X86
  return CpuHasAvx2Fma();
#else
  return false;
#endif
}

void MatMul(int m, int n, int k, const float* a, int lda, const float* b,
            int ldb, float* c, int ldc) {
#ifdef MUGL_MATMUL_X86
  if (CpuHasAvx2Fma()) {
    MatMulAvx2(m, n, k, a, lda, b, ldb, c, ldc);
    return;
  }
#endif
  MatMulScalar(m, n, k, a, lda, b, ldb, c, ldc);
}

}  // namespace mugl
