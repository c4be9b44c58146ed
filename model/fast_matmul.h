// The fast decoder's matrix product, C = A . B (row-major, any strides), with
// a fixed reduction order: every element of C is the fused multiply-add chain
// c = fma(a[i][k], b[k][j], c) over k = 0, 1, ..., K - 1 from c = 0, whatever
// M, N, the element's row and column, or the pointers' alignment. So a row
// (or column) of C has the same bytes computed alone or among others: what
// makes the fast path's motions independent of their batch. The kernel is
// chosen at run time (cpu_features.h): AVX-512 (16 lanes), AVX2 + FMA (8
// lanes) or std::fma, each computing the same chain, so the same bytes.
//
// Who may call it: the fast decoder (and its tests). Pure function on caller
// buffers; thread-safe.
#ifndef MUGL_MODEL_FAST_MATMUL_H_
#define MUGL_MODEL_FAST_MATMUL_H_

namespace mugl {

// C (m x n, row stride ldc) = A (m x k, lda) . B (k x n, ldb). C must not
// overlap A or B.
void MatMul(int m, int n, int k, const float* a, int lda, const float* b,
            int ldb, float* c, int ldc);

}  // namespace mugl

#endif  // MUGL_MODEL_FAST_MATMUL_H_
