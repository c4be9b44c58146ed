#include "model/fast_rotation.h"

#include <cmath>

#include "model/cpu_features.h"
#include "motion/rotation.h"

#if defined(__x86_64__)
#include <immintrin.h>
#define MUGL_ROTATION_X86 1
#endif

namespace mugl {
namespace {

#ifdef MUGL_ROTATION_X86
#define MUGL_TARGET_AVX2 __attribute__((target("avx2")))

// ax bx + ay by + az bz, left to right, as the scalar code rounds it.
MUGL_TARGET_AVX2 inline __m256 Dot(__m256 ax, __m256 ay, __m256 az, __m256 bx,
                                   __m256 by, __m256 bz) {
  return _mm256_add_ps(
      _mm256_add_ps(_mm256_mul_ps(ax, bx), _mm256_mul_ps(ay, by)),
      _mm256_mul_ps(az, bz));
}

// Eight joints: x6 (8 x 6) to r9 (8 x 9), through lane-major copies. Each
// lane computes what Rot6dToRotmat computes, operation for operation.
MUGL_TARGET_AVX2 void EightJoints(const float* x6, float* r9) {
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

MUGL_TARGET_AVX2 inline __m256 Ge(__m256 a, __m256 b) {
  return _mm256_cmp_ps(a, b, _CMP_GE_OQ);
}

// mask ? if_set : otherwise, lane by lane.
MUGL_TARGET_AVX2 inline __m256 Pick(__m256 mask, __m256 if_set,
                                    __m256 otherwise) {
  return _mm256_blendv_ps(otherwise, if_set, mask);
}

// Eight matrices r9 (8 x 9) to quaternions wxyz (8 x 4), each lane what
// RotmatToQuaternion computes, operation for operation: the four branches'
// candidates computed in every lane, the branch taken chosen by the same
// comparisons (ordered: false for NaN, as in the scalar code).
MUGL_TARGET_AVX2 void EightQuaternions(const float* r9, float* wxyz) {
  alignas(32) float in[9][8];
  for (int j = 0; j < 8; ++j) {
    for (int c = 0; c < 9; ++c) in[c][j] = r9[j * 9 + c];
  }
  const __m256 r00 = _mm256_load_ps(in[0]), r01 = _mm256_load_ps(in[1]),
               r02 = _mm256_load_ps(in[2]), r10 = _mm256_load_ps(in[3]),
               r11 = _mm256_load_ps(in[4]), r12 = _mm256_load_ps(in[5]),
               r20 = _mm256_load_ps(in[6]), r21 = _mm256_load_ps(in[7]),
               r22 = _mm256_load_ps(in[8]);
  const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.0f);
  const __m256 trace = _mm256_add_ps(_mm256_add_ps(r00, r11), r22);
  const __m256 c0 = _mm256_and_ps(_mm256_and_ps(Ge(trace, r00), Ge(trace, r11)),
                                  Ge(trace, r22));
  const __m256 c1 =
      _mm256_andnot_ps(c0, _mm256_and_ps(Ge(r00, r11), Ge(r00, r22)));
  const __m256 c2 = _mm256_andnot_ps(_mm256_or_ps(c0, c1), Ge(r11, r22));
  const __m256 c3 =
      _mm256_andnot_ps(_mm256_or_ps(_mm256_or_ps(c0, c1), c2),
                       _mm256_castsi256_ps(_mm256_set1_epi32(-1)));
  const __m256 arg0 = _mm256_add_ps(one, trace);
  const __m256 arg1 =
      _mm256_sub_ps(_mm256_sub_ps(_mm256_add_ps(one, r00), r11), r22);
  const __m256 arg2 =
      _mm256_sub_ps(_mm256_add_ps(_mm256_sub_ps(one, r00), r11), r22);
  const __m256 arg3 =
      _mm256_add_ps(_mm256_sub_ps(_mm256_sub_ps(one, r00), r11), r22);
  const __m256 arg = Pick(c0, arg0, Pick(c1, arg1, Pick(c2, arg2, arg3)));
  // std::max(arg, 0.0f) is arg unless arg < 0: max_ps(0, arg) returns its
  // second operand for NaN and for zeros of either sign alike.
  const __m256 s = _mm256_mul_ps(_mm256_set1_ps(2.0f),
                                 _mm256_sqrt_ps(_mm256_max_ps(zero, arg)));
  const __m256 quarter = _mm256_mul_ps(_mm256_set1_ps(0.25f), s);
  const __m256 da = _mm256_sub_ps(r21, r12), db = _mm256_sub_ps(r02, r20),
               dc = _mm256_sub_ps(r10, r01), sa = _mm256_add_ps(r01, r10),
               sb = _mm256_add_ps(r02, r20), sc = _mm256_add_ps(r12, r21);
  const __m256 w =
      Pick(c0, quarter, _mm256_div_ps(Pick(c1, da, Pick(c2, db, dc)), s));
  const __m256 x =
      Pick(c1, quarter, _mm256_div_ps(Pick(c0, da, Pick(c2, sa, sb)), s));
  const __m256 y =
      Pick(c2, quarter, _mm256_div_ps(Pick(c0, db, Pick(c1, sa, sc)), s));
  const __m256 z =
      Pick(c3, quarter, _mm256_div_ps(Pick(c0, dc, Pick(c1, sb, sc)), s));
  const __m256 norm = _mm256_sqrt_ps(_mm256_add_ps(
      _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(w, w), _mm256_mul_ps(x, x)),
                    _mm256_mul_ps(y, y)),
      _mm256_mul_ps(z, z)));
  // The scalar guard !(norm > 0) || !isfinite(norm), inverted.
  const __m256 good =
      _mm256_and_ps(_mm256_cmp_ps(norm, zero, _CMP_GT_OQ),
                    _mm256_cmp_ps(norm, _mm256_set1_ps(INFINITY), _CMP_LT_OQ));
  const __m256 sign =
      Pick(_mm256_cmp_ps(w, zero, _CMP_LT_OQ), _mm256_set1_ps(-1.0f), one);
  const __m256 scale = _mm256_div_ps(sign, norm);
  const __m256 columns[4] = {Pick(good, _mm256_mul_ps(w, scale), one),
                             Pick(good, _mm256_mul_ps(x, scale), zero),
                             Pick(good, _mm256_mul_ps(y, scale), zero),
                             Pick(good, _mm256_mul_ps(z, scale), zero)};
  alignas(32) float out[4][8];
  for (int c = 0; c < 4; ++c) _mm256_store_ps(out[c], columns[c]);
  for (int j = 0; j < 8; ++j) {
    for (int c = 0; c < 4; ++c) wxyz[j * 4 + c] = out[c][j];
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

void FastRotmatToQuaternionBatch(const float* r9, size_t count, float* wxyz) {
  size_t i = 0;
#ifdef MUGL_ROTATION_X86
  if (ActiveVectorIsa() >= VectorIsa::kAvx2Fma) {
    for (; i + 8 <= count; i += 8) EightQuaternions(r9 + 9 * i, wxyz + 4 * i);
  }
#endif
  for (; i < count; ++i) RotmatToQuaternion(r9 + 9 * i, wxyz + 4 * i);
}

}  // namespace mugl
