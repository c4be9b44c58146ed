#include "model/fast_rotation.h"

#include "model/cpu_features.h"
#include "motion/rotation.h"

#if defined(__x86_64__)
#include <immintrin.h>
#define MUGL_ROTATION_X86 1
#endif

namespace mugl {
namespace {

#ifdef MUGL_ROTATION_X86
#define MUGL_AVX2 __attribute__((target("avx2")))

// ax bx + ay by + az bz, left to right, as the scalar code rounds it.
MUGL_AVX2 inline __m256 Dot(__m256 ax, __m256 ay, __m256 az, __m256 bx,
                            __m256 by, __m256 bz) {
  return _mm256_add_ps(
      _mm256_add_ps(_mm256_mul_ps(ax, bx), _mm256_mul_ps(ay, by)),
      _mm256_mul_ps(az, bz));
}

// Eight joints: x6 (8 x 6) to r9 (8 x 9), through lane-major copies. Each
// lane computes what Rot6dToRotmat computes, operation for operation.
MUGL_AVX2 void EightJoints(const float* x6, float* r9) {
  alignas(32) float in[6][8];
  for (int j = 0; j < 8; ++j) {
    for (int c = 0; c < 6; ++c) in[c][j] = x6[j * 6 + c];
  }
  const __m256 a1x = _mm256_load_ps(in[0]), a1y = _mm256_load_ps(in[2]),
               a1z = _mm256_load_ps(in[4]);
  const __m256 a2x = _mm256_load_ps(in[1]), a2y = _mm256_load_ps(in[3]),
               a2z = _mm256_load_ps(in[5]);
  const __m256 eps = _mm256_set1_ps(kRot6dEps);
  // std::max(v, eps) is v unless v < eps: max_ps(eps, v) picks v on ties
  // and NaN alike.
  const __m256 n1 =
      _mm256_max_ps(eps, _mm256_sqrt_ps(Dot(a1x, a1y, a1z, a1x, a1y, a1z)));
  const __m256 b1x = _mm256_div_ps(a1x, n1), b1y = _mm256_div_ps(a1y, n1),
               b1z = _mm256_div_ps(a1z, n1);
  const __m256 d = Dot(b1x, b1y, b1z, a2x, a2y, a2z);
  const __m256 ux = _mm256_sub_ps(a2x, _mm256_mul_ps(d, b1x));
  const __m256 uy = _mm256_sub_ps(a2y, _mm256_mul_ps(d, b1y));
  const __m256 uz = _mm256_sub_ps(a2z, _mm256_mul_ps(d, b1z));
  const __m256 n2 =
      _mm256_max_ps(eps, _mm256_sqrt_ps(Dot(ux, uy, uz, ux, uy, uz)));
  const __m256 b2x = _mm256_div_ps(ux, n2), b2y = _mm256_div_ps(uy, n2),
               b2z = _mm256_div_ps(uz, n2);
  const __m256 b3x =
      _mm256_sub_ps(_mm256_mul_ps(b1y, b2z), _mm256_mul_ps(b1z, b2y));
  const __m256 b3y =
      _mm256_sub_ps(_mm256_mul_ps(b1z, b2x), _mm256_mul_ps(b1x, b2z));
  const __m256 b3z =
      _mm256_sub_ps(_mm256_mul_ps(b1x, b2y), _mm256_mul_ps(b1y, b2x));
  alignas(32) float out[9][8];
  const __m256 columns[9] = {b1x, b2x, b3x, b1y, b2y, b3y, b1z, b2z, b3z};
  for (int c = 0; c < 9; ++c) _mm256_store_ps(out[c], columns[c]);
  for (int j = 0; j < 8; ++j) {
    for (int c = 0; c < 9; ++c) r9[j * 9 + c] = out[c][j];
  }
}

#endif

}  // namespace

void FastRot6dToRotmatBatch(const float* x6, size_t count, float* r9) {
  size_t i = 0;
#ifdef MUGL_ROTATION_X86
  if (ActiveVectorIsa() >= VectorIsa::kAvx2Fma) {
    for (; i + 8 <= count; i += 8) EightJoints(x6 + 6 * i, r9 + 9 * i);
  }
#endif
  Rot6dToRotmatBatch(x6 + 6 * i, count - i, r9 + 9 * i);
}

}  // namespace mugl
