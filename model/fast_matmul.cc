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
#define MUGL_TARGET_AVX2_FMA __attribute__((target("avx2,fma")))

// Rows [0, R) of C, columns [j, j + 8 V), V = 1 or 2: R x V accumulators of
// 8 lanes, named one by one so that they stay in registers (GCC keeps an
// array of them in memory, storing every one at every step).
template <int R, int V>
MUGL_TARGET_AVX2_FMA inline void Tile(int k, const float* a, int lda,
                                      const float* b, int ldb, float* c,
                                      int ldc) {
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
MUGL_TARGET_AVX2_FMA inline void MaskedTile(int k, int width, const float* a,
                                            int lda, const float* b, int ldb,
                                            float* c, int ldc) {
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
MUGL_TARGET_AVX2_FMA void RowBlock(int n, int k, const float* a, int lda,
                                   const float* b, int ldb, float* c, int ldc) {
  int j = 0;
  for (; j + 16 <= n; j += 16) Tile<R, 2>(k, a, lda, b + j, ldb, c + j, ldc);
  for (; j + 8 <= n; j += 8) Tile<R, 1>(k, a, lda, b + j, ldb, c + j, ldc);
  if (j < n) MaskedTile<R>(k, n - j, a, lda, b + j, ldb, c + j, ldc);
}

MUGL_TARGET_AVX2_FMA void MatMulAvx2(int m, int n, int k, const float* a,
                                     int lda, const float* b, int ldb, float* c,
                                     int ldc) {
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

#define MUGL_TARGET_AVX512F __attribute__((target("avx512f")))

// The AVX-512 twin of Tile: rows [0, R) of C, columns [j, j + 16 V), R <= 8,
// the last vector masked to `mask`'s lanes (masked loads never fault). Each
// lane is the same fma chain as Tile's and MatMulScalar's.
template <int R, int V>
MUGL_TARGET_AVX512F inline void Tile16(int k, __mmask16 mask, const float* a,
                                       int lda, const float* b, int ldb,
                                       float* c, int ldc) {
  static_assert(R >= 1 && R <= 8 && (V == 1 || V == 2), "tile shape");
  const __mmask16 mask0 = V == 1 ? mask : __mmask16(0xFFFF);
  __m512 c00 = _mm512_setzero_ps(), c01 = c00, c10 = c00, c11 = c00, c20 = c00,
         c21 = c00, c30 = c00, c31 = c00, c40 = c00, c41 = c00, c50 = c00,
         c51 = c00, c60 = c00, c61 = c00, c70 = c00, c71 = c00;
  const float* a0 = a;
  const float* a1 = a + (R > 1 ? 1 : 0) * static_cast<long>(lda);
  const float* a2 = a + (R > 2 ? 2 : 0) * static_cast<long>(lda);
  const float* a3 = a + (R > 3 ? 3 : 0) * static_cast<long>(lda);
  const float* a4 = a + (R > 4 ? 4 : 0) * static_cast<long>(lda);
  const float* a5 = a + (R > 5 ? 5 : 0) * static_cast<long>(lda);
  const float* a6 = a + (R > 6 ? 6 : 0) * static_cast<long>(lda);
  const float* a7 = a + (R > 7 ? 7 : 0) * static_cast<long>(lda);
  for (int p = 0; p < k; ++p) {
    const float* bp = b + static_cast<long>(p) * ldb;
    const __m512 b0 = _mm512_maskz_loadu_ps(mask0, bp);
    const __m512 b1 = V == 2 ? _mm512_maskz_loadu_ps(mask, bp + 16) : b0;
#define MUGL_TILE_ROW(r)                                              \
  if constexpr (R > r) {                                              \
    const __m512 ar = _mm512_set1_ps(a##r[p]);                        \
    c##r##0 = _mm512_fmadd_ps(ar, b0, c##r##0);                       \
    if constexpr (V == 2) c##r##1 = _mm512_fmadd_ps(ar, b1, c##r##1); \
  }
    MUGL_TILE_ROW(0)
    MUGL_TILE_ROW(1)
    MUGL_TILE_ROW(2)
    MUGL_TILE_ROW(3)
    MUGL_TILE_ROW(4)
    MUGL_TILE_ROW(5)
    MUGL_TILE_ROW(6)
    MUGL_TILE_ROW(7)
#undef MUGL_TILE_ROW
  }
#define MUGL_STORE_ROW(r)                                                  \
  if constexpr (R > r) {                                                   \
    _mm512_mask_storeu_ps(c + r * static_cast<long>(ldc), mask0, c##r##0); \
    if constexpr (V == 2) {                                                \
      _mm512_mask_storeu_ps(c + r * static_cast<long>(ldc) + 16, mask,     \
                            c##r##1);                                      \
    }                                                                      \
  }
  MUGL_STORE_ROW(0)
  MUGL_STORE_ROW(1)
  MUGL_STORE_ROW(2)
  MUGL_STORE_ROW(3)
  MUGL_STORE_ROW(4)
  MUGL_STORE_ROW(5)
  MUGL_STORE_ROW(6)
  MUGL_STORE_ROW(7)
#undef MUGL_STORE_ROW
}

// R rows of C, all n columns: tiles of 32, then one of up to 32 with its
// last vector masked.
template <int R>
MUGL_TARGET_AVX512F void RowBlock16(int n, int k, const float* a, int lda,
                                    const float* b, int ldb, float* c,
                                    int ldc) {
  int j = 0;
  for (; j + 32 <= n; j += 32) {
    Tile16<R, 2>(k, 0xFFFF, a, lda, b + j, ldb, c + j, ldc);
  }
  const int rest = n - j;
  if (rest > 16) {
    const __mmask16 mask = static_cast<__mmask16>((1u << (rest - 16)) - 1);
    Tile16<R, 2>(k, mask, a, lda, b + j, ldb, c + j, ldc);
  } else if (rest > 0) {
    const __mmask16 mask = static_cast<__mmask16>((1u << rest) - 1);
    Tile16<R, 1>(k, mask, a, lda, b + j, ldb, c + j, ldc);
  }
}

MUGL_TARGET_AVX512F void MatMulAvx512(int m, int n, int k, const float* a,
                                      int lda, const float* b, int ldb,
                                      float* c, int ldc) {
  constexpr int kRows = 8;  // 8 x 2 accumulators + 2 B vectors + 1 A
  int i = 0;
  for (; i + kRows <= m; i += kRows) {
    RowBlock16<kRows>(n, k, a + static_cast<long>(i) * lda, lda, b, ldb,
                      c + static_cast<long>(i) * ldc, ldc);
  }
  const float* ai = a + static_cast<long>(i) * lda;
  float* ci = c + static_cast<long>(i) * ldc;
  switch (m - i) {
    case 7:
      RowBlock16<7>(n, k, ai, lda, b, ldb, ci, ldc);
      break;
    case 6:
      RowBlock16<6>(n, k, ai, lda, b, ldb, ci, ldc);
      break;
    case 5:
      RowBlock16<5>(n, k, ai, lda, b, ldb, ci, ldc);
      break;
    case 4:
      RowBlock16<4>(n, k, ai, lda, b, ldb, ci, ldc);
      break;
    case 3:
      RowBlock16<3>(n, k, ai, lda, b, ldb, ci, ldc);
      break;
    case 2:
      RowBlock16<2>(n, k, ai, lda, b, ldb, ci, ldc);
      break;
    case 1:
      RowBlock16<1>(n, k, ai, lda, b, ldb, ci, ldc);
      break;
    default:
      break;
  }
}
#endif

}  // namespace

void MatMul(int m, int n, int k, const float* a, int lda, const float* b,
            int ldb, float* c, int ldc) {
  switch (ActiveVectorIsa()) {
#ifdef MUGL_MATMUL_X86
    case VectorIsa::kAvx512:
      MatMulAvx512(m, n, k, a, lda, b, ldb, c, ldc);
      return;
    case VectorIsa::kAvx2Fma:
      MatMulAvx2(m, n, k, a, lda, b, ldb, c, ldc);
      return;
#endif
    default:
      MatMulScalar(m, n, k, a, lda, b, ldb, c, ldc);
  }
}

}  // namespace mugl
