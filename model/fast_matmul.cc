#include "model/fast_matmul.h"

#include <cmath>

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

// Rows [0, R) of C, columns [j, j + 8 V): R x V accumulators of 8 lanes.
template <int R, int V>
MUGL_AVX2 inline void Tile(int k, const float* a, int lda, const float* b,
                           int ldb, float* c, int ldc) {
  __m256 acc[R][V];
  for (int r = 0; r < R; ++r) {
    for (int v = 0; v < V; ++v) acc[r][v] = _mm256_setzero_ps();
  }
  for (int p = 0; p < k; ++p) {
    const float* bp = b + static_cast<long>(p) * ldb;
    __m256 bv[V];
    for (int v = 0; v < V; ++v) bv[v] = _mm256_loadu_ps(bp + 8 * v);
    for (int r = 0; r < R; ++r) {
      const __m256 ar = _mm256_broadcast_ss(a + static_cast<long>(r) * lda + p);
      for (int v = 0; v < V; ++v)
        acc[r][v] = _mm256_fmadd_ps(ar, bv[v], acc[r][v]);
    }
  }
  for (int r = 0; r < R; ++r) {
    for (int v = 0; v < V; ++v) {
      _mm256_storeu_ps(c + static_cast<long>(r) * ldc + 8 * v, acc[r][v]);
    }
  }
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

bool CpuHasAvx2Fma() {
  static const bool has =
      __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return has;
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
