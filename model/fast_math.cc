#include "model/fast_math.h"

#include <cmath>
#include <cstdint>
#include <cstring>

#include "model/cpu_features.h"

#if defined(__x86_64__)
#include <immintrin.h>
// The 8- and 16-lane kernels are compiled for AVX2 + FMA and AVX-512F
// whatever the build's flags and chosen at run time (ActiveVectorIsa), so a
// portable build keeps them.
#define MUGL_FAST_MATH_AVX2 1
#define MUGL_TARGET_AVX2_FMA __attribute__((target("avx2,fma")))
#define MUGL_TARGET_AVX512F __attribute__((target("avx512f")))
// GCC 12's AVX-512 intrinsics initialise _mm512_undefined_ps from itself,
// which -Wmaybe-uninitialized then reports in every caller (GCC bug 105593,
// fixed in GCC 13).
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#endif

namespace mugl {
namespace {

// One element's operations, which every kernel below performs in this order
// whatever its lane width (so scalar, AVX2 and AVX-512 give the same bytes;
// fast_math.cc is built with -ffp-contract=off so that no compiler fuses
// them differently):
//   exp(x): x clamped to [-87, 88] (max, then min: a NaN becomes -87);
//     n = round-to-nearest-even(x * log2 e); r = fma(-n, ln2_hi, x);
//     r = fma(-n, ln2_lo, r); p = the degree-6 Taylor polynomial of e^r by
//     Horner's rule in fma steps (|r| <= ln2 / 2: truncation error < 1.2e-7
//     relative); the result p * 2^n, 2^n built from the exponent bits.
//   sigmoid(x) = 1 / (1 + exp(0 - x)), a true division.
//   swish(x) = x * sigmoid(x).
constexpr float kLog2e = 1.44269504088896341f;
constexpr float kLn2Hi = 0.693359375f;
constexpr float kLn2Lo = -2.12194440e-4f;
constexpr float kExpCoefficients[7] = {
    1.0f / 720.0f, 1.0f / 120.0f, 1.0f / 24.0f, 1.0f / 6.0f, 0.5f, 1.0f, 1.0f};

inline float ExpKernel(float x) {
  x = x > -87.0f ? x : -87.0f;
  x = x < 88.0f ? x : 88.0f;
  const float n = std::nearbyint(x * kLog2e);
  float r = std::fma(-n, kLn2Hi, x);
  r = std::fma(-n, kLn2Lo, r);
  float p = kExpCoefficients[0];
  for (int i = 1; i < 7; ++i) p = std::fma(p, r, kExpCoefficients[i]);
  const int32_t bits = (static_cast<int32_t>(n) + 127) << 23;
  float scale;
  std::memcpy(&scale, &bits, sizeof(scale));
  return p * scale;
}

inline float SigmoidKernel(float x) {
  return 1.0f / (1.0f + ExpKernel(0.0f - x));
}

inline float SwishKernel(float x) { return x * SigmoidKernel(x); }

void BiasSwishScalar(float* x, size_t n, float bias) {
  for (size_t i = 0; i < n; ++i) x[i] = SwishKernel(x[i] + bias);
}

void ResidualSwishScalar(float* y, const float* s, size_t n, float bias_y,
                         float bias_s) {
  for (size_t i = 0; i < n; ++i) {
    y[i] = SwishKernel(SwishKernel(y[i] + bias_y) + s[i] + bias_s);
  }
}

void ScalarResidualBlockScalar(const float* x, float* out, size_t n, float a1,
                               float c1, float a2, float c2, float a3,
                               float c3) {
  for (size_t i = 0; i < n; ++i) {
    const float v = x[i];
    float y = SwishKernel(std::fma(a1, v, c1));
    y = SwishKernel(std::fma(a2, y, c2));
    out[i] = SwishKernel(y + std::fma(a3, v, c3));
  }
}

#ifdef MUGL_FAST_MATH_AVX2
// Eight lanes of ExpKernel.
MUGL_TARGET_AVX2_FMA inline __m256 Exp8(__m256 x) {
  x = _mm256_min_ps(_mm256_max_ps(x, _mm256_set1_ps(-87.0f)),
                    _mm256_set1_ps(88.0f));
  const __m256 n =
      _mm256_round_ps(_mm256_mul_ps(x, _mm256_set1_ps(kLog2e)),
                      _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  __m256 r = _mm256_fnmadd_ps(n, _mm256_set1_ps(kLn2Hi), x);
  r = _mm256_fnmadd_ps(n, _mm256_set1_ps(kLn2Lo), r);
  __m256 p = _mm256_set1_ps(kExpCoefficients[0]);
  for (int i = 1; i < 7; ++i) {
    p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(kExpCoefficients[i]));
  }
  const __m256i bits = _mm256_slli_epi32(
      _mm256_add_epi32(_mm256_cvtps_epi32(n), _mm256_set1_epi32(127)), 23);
  return _mm256_mul_ps(p, _mm256_castsi256_ps(bits));
}

MUGL_TARGET_AVX2_FMA inline __m256 Sigmoid8(__m256 x) {
  const __m256 e = Exp8(_mm256_sub_ps(_mm256_setzero_ps(), x));
  return _mm256_div_ps(_mm256_set1_ps(1.0f),
                       _mm256_add_ps(_mm256_set1_ps(1.0f), e));
}

MUGL_TARGET_AVX2_FMA inline __m256 Swish8(__m256 x) {
  return _mm256_mul_ps(x, Sigmoid8(x));
}

// The last n % 8 elements through the same 8-lane kernel as the others:
// `tail` elements copied into a zero-padded lane block and back.
struct Lanes {
  // The tail's first `tail` elements, the rest zero.
  alignas(32) float v[8] = {};
  Lanes(const float* x, size_t tail) {
    for (size_t i = 0; i < tail; ++i) v[i] = x[i];
  }
  MUGL_TARGET_AVX2_FMA __m256 Load() const { return _mm256_load_ps(v); }
  MUGL_TARGET_AVX2_FMA static void Store(__m256 value, float* x, size_t tail) {
    alignas(32) float out[8];
    _mm256_store_ps(out, value);
    for (size_t i = 0; i < tail; ++i) x[i] = out[i];
  }
};

MUGL_TARGET_AVX2_FMA void BiasSwishAvx2(float* x, size_t n, float bias) {
  size_t i = 0;
  const __m256 b = _mm256_set1_ps(bias);
  for (; i + 8 <= n; i += 8) {
    _mm256_storeu_ps(x + i, Swish8(_mm256_add_ps(_mm256_loadu_ps(x + i), b)));
  }
  if (i < n) {
    const size_t tail = n - i;
    Lanes::Store(Swish8(_mm256_add_ps(Lanes(x + i, tail).Load(), b)), x + i,
                 tail);
  }
}

MUGL_TARGET_AVX2_FMA inline __m256 ResidualSwish8(__m256 y, __m256 s, __m256 by,
                                                  __m256 bs) {
  const __m256 inner = Swish8(_mm256_add_ps(y, by));
  return Swish8(_mm256_add_ps(_mm256_add_ps(inner, s), bs));
}

MUGL_TARGET_AVX2_FMA void ResidualSwishAvx2(float* y, const float* s, size_t n,
                                            float bias_y, float bias_s) {
  size_t i = 0;
  const __m256 by = _mm256_set1_ps(bias_y), bs = _mm256_set1_ps(bias_s);
  for (; i + 8 <= n; i += 8) {
    _mm256_storeu_ps(y + i, ResidualSwish8(_mm256_loadu_ps(y + i),
                                           _mm256_loadu_ps(s + i), by, bs));
  }
  if (i < n) {
    const size_t tail = n - i;
    Lanes::Store(ResidualSwish8(Lanes(y + i, tail).Load(),
                                Lanes(s + i, tail).Load(), by, bs),
                 y + i, tail);
  }
}

MUGL_TARGET_AVX2_FMA inline __m256 ScalarBlock8(__m256 v, const float* k) {
  __m256 y =
      Swish8(_mm256_fmadd_ps(_mm256_set1_ps(k[0]), v, _mm256_set1_ps(k[1])));
  y = Swish8(_mm256_fmadd_ps(_mm256_set1_ps(k[2]), y, _mm256_set1_ps(k[3])));
  const __m256 shortcut =
      _mm256_fmadd_ps(_mm256_set1_ps(k[4]), v, _mm256_set1_ps(k[5]));
  return Swish8(_mm256_add_ps(y, shortcut));
}

MUGL_TARGET_AVX2_FMA void ScalarResidualBlockAvx2(const float* x, float* out,
                                                  size_t n, const float* k) {
  size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    _mm256_storeu_ps(out + i, ScalarBlock8(_mm256_loadu_ps(x + i), k));
  }
  if (i < n) {
    const size_t tail = n - i;
    Lanes::Store(ScalarBlock8(Lanes(x + i, tail).Load(), k), out + i, tail);
  }
}

// Sixteen lanes of ExpKernel (AVX-512F), the same operations.
MUGL_TARGET_AVX512F inline __m512 Exp16(__m512 x) {
  x = _mm512_min_ps(_mm512_max_ps(x, _mm512_set1_ps(-87.0f)),
                    _mm512_set1_ps(88.0f));
  const __m512 n =
      _mm512_roundscale_ps(_mm512_mul_ps(x, _mm512_set1_ps(kLog2e)),
                           _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  __m512 r = _mm512_fnmadd_ps(n, _mm512_set1_ps(kLn2Hi), x);
  r = _mm512_fnmadd_ps(n, _mm512_set1_ps(kLn2Lo), r);
  __m512 p = _mm512_set1_ps(kExpCoefficients[0]);
  for (int i = 1; i < 7; ++i) {
    p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(kExpCoefficients[i]));
  }
  const __m512i bits = _mm512_slli_epi32(
      _mm512_add_epi32(_mm512_cvtps_epi32(n), _mm512_set1_epi32(127)), 23);
  return _mm512_mul_ps(p, _mm512_castsi512_ps(bits));
}

MUGL_TARGET_AVX512F inline __m512 Sigmoid16(__m512 x) {
  const __m512 e = Exp16(_mm512_sub_ps(_mm512_setzero_ps(), x));
  return _mm512_div_ps(_mm512_set1_ps(1.0f),
                       _mm512_add_ps(_mm512_set1_ps(1.0f), e));
}

MUGL_TARGET_AVX512F inline __m512 Swish16(__m512 x) {
  return _mm512_mul_ps(x, Sigmoid16(x));
}

// The lanes of elements [i, i + 16) that exist in an array of n (masked
// loads read nothing, and so never fault, past them).
MUGL_TARGET_AVX512F inline __mmask16 Mask16(size_t i, size_t n) {
  return n - i >= 16 ? __mmask16(0xFFFF)
                     : static_cast<__mmask16>((1u << (n - i)) - 1);
}

MUGL_TARGET_AVX512F void BiasSwishAvx512(float* x, size_t n, float bias) {
  const __m512 b = _mm512_set1_ps(bias);
  for (size_t i = 0; i < n; i += 16) {
    const __mmask16 mask = Mask16(i, n);
    const __m512 v = _mm512_maskz_loadu_ps(mask, x + i);
    _mm512_mask_storeu_ps(x + i, mask, Swish16(_mm512_add_ps(v, b)));
  }
}

MUGL_TARGET_AVX512F void ResidualSwishAvx512(float* y, const float* s, size_t n,
                                             float bias_y, float bias_s) {
  const __m512 by = _mm512_set1_ps(bias_y), bs = _mm512_set1_ps(bias_s);
  for (size_t i = 0; i < n; i += 16) {
    const __mmask16 mask = Mask16(i, n);
    const __m512 inner =
        Swish16(_mm512_add_ps(_mm512_maskz_loadu_ps(mask, y + i), by));
    const __m512 sum = _mm512_add_ps(
        _mm512_add_ps(inner, _mm512_maskz_loadu_ps(mask, s + i)), bs);
    _mm512_mask_storeu_ps(y + i, mask, Swish16(sum));
  }
}

MUGL_TARGET_AVX512F void ScalarResidualBlockAvx512(const float* x, float* out,
                                                   size_t n, const float* k) {
  const __m512 a1 = _mm512_set1_ps(k[0]), c1 = _mm512_set1_ps(k[1]),
               a2 = _mm512_set1_ps(k[2]), c2 = _mm512_set1_ps(k[3]),
               a3 = _mm512_set1_ps(k[4]), c3 = _mm512_set1_ps(k[5]);
  for (size_t i = 0; i < n; i += 16) {
    const __mmask16 mask = Mask16(i, n);
    const __m512 v = _mm512_maskz_loadu_ps(mask, x + i);
    __m512 y = Swish16(_mm512_fmadd_ps(a1, v, c1));
    y = Swish16(_mm512_fmadd_ps(a2, y, c2));
    const __m512 shortcut = _mm512_fmadd_ps(a3, v, c3);
    _mm512_mask_storeu_ps(out + i, mask, Swish16(_mm512_add_ps(y, shortcut)));
  }
}

MUGL_TARGET_AVX2_FMA void SigmoidArrayAvx2(const float* x, float* y, size_t n) {
  size_t i = 0;
  for (; i + 8 <= n; i += 8) {
    _mm256_storeu_ps(y + i, Sigmoid8(_mm256_loadu_ps(x + i)));
  }
  if (i < n) {
    const size_t tail = n - i;
    Lanes::Store(Sigmoid8(Lanes(x + i, tail).Load()), y + i, tail);
  }
}

MUGL_TARGET_AVX512F void SigmoidArrayAvx512(const float* x, float* y,
                                            size_t n) {
  for (size_t i = 0; i < n; i += 16) {
    const __mmask16 mask = Mask16(i, n);
    _mm512_mask_storeu_ps(y + i, mask,
                          Sigmoid16(_mm512_maskz_loadu_ps(mask, x + i)));
  }
}
#endif

}  // namespace

float FastExp(float x) { return ExpKernel(x); }

float FastSigmoid(float x) { return SigmoidKernel(x); }

void BiasSwish(float* x, size_t n, float bias) {
  switch (ActiveVectorIsa()) {
#ifdef MUGL_FAST_MATH_AVX2
    case VectorIsa::kAvx512:
      return BiasSwishAvx512(x, n, bias);
    case VectorIsa::kAvx2Fma:
      return BiasSwishAvx2(x, n, bias);
#endif
    default:
      return BiasSwishScalar(x, n, bias);
  }
}

void ResidualSwish(float* y, const float* s, size_t n, float bias_y,
                   float bias_s) {
  switch (ActiveVectorIsa()) {
#ifdef MUGL_FAST_MATH_AVX2
    case VectorIsa::kAvx512:
      return ResidualSwishAvx512(y, s, n, bias_y, bias_s);
    case VectorIsa::kAvx2Fma:
      return ResidualSwishAvx2(y, s, n, bias_y, bias_s);
#endif
    default:
      return ResidualSwishScalar(y, s, n, bias_y, bias_s);
  }
}

void ScalarResidualBlock(const float* x, float* out, size_t n, float a1,
                         float c1, float a2, float c2, float a3, float c3) {
  const float k[6] = {a1, c1, a2, c2, a3, c3};
  switch (ActiveVectorIsa()) {
#ifdef MUGL_FAST_MATH_AVX2
    case VectorIsa::kAvx512:
      return ScalarResidualBlockAvx512(x, out, n, k);
    case VectorIsa::kAvx2Fma:
      return ScalarResidualBlockAvx2(x, out, n, k);
#endif
    default:
      return ScalarResidualBlockScalar(x, out, n, a1, c1, a2, c2, a3, c3);
  }
}

void SigmoidArray(const float* x, float* y, size_t n) {
  switch (ActiveVectorIsa()) {
#ifdef MUGL_FAST_MATH_AVX2
    case VectorIsa::kAvx512:
      return SigmoidArrayAvx512(x, y, n);
    case VectorIsa::kAvx2Fma:
      return SigmoidArrayAvx2(x, y, n);
#endif
    default:
      for (size_t i = 0; i < n; ++i) y[i] = SigmoidKernel(x[i]);
  }
}

}  // namespace mugl
