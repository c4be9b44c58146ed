#include "model/fast_math.h"

#include <cmath>
#include <cstdint>
#include <cstring>

#include "model/cpu_features.h"

#if defined(__x86_64__)
#include <immintrin.h>
// The 8-lane kernels are compiled for AVX2 + FMA whatever the build's flags
// and chosen at run time (CpuHasAvx2Fma), so a portable build keeps them.
#define MUGL_FAST_MATH_AVX2 1
#define MUGL_AVX2 __attribute__((target("avx2,fma")))
#endif

namespace mugl {
namespace {

// Branch-free exp so that the loops below vectorise: x = n ln2 + r with
// |r| <= ln2 / 2, exp(r) by its degree-6 Taylor polynomial (truncation error
// < 1.2e-7 relative), 2^n by building the float's exponent bits.
inline float ExpKernel(float x) {
  x = x < -87.0f ? -87.0f : x;
  x = x > 88.0f ? 88.0f : x;
  // Round to nearest by the 1.5 * 2^23 trick (|x log2 e| < 2^22 here).
  const float n = (x * 1.44269504088896341f + 12582912.0f) - 12582912.0f;
  float r = x - n * 0.693359375f;
  r = r - n * -2.12194440e-4f;
  float p = 1.0f / 720.0f;
  p = p * r + 1.0f / 120.0f;
  p = p * r + 1.0f / 24.0f;
  p = p * r + 1.0f / 6.0f;
  p = p * r + 0.5f;
  p = p * r + 1.0f;
  p = p * r + 1.0f;
  const int32_t bits = (static_cast<int32_t>(n) + 127) << 23;
  float scale;
  std::memcpy(&scale, &bits, sizeof(scale));
  return p * scale;
}

inline float SwishKernel(float x) { return x / (1.0f + ExpKernel(-x)); }

#ifdef MUGL_FAST_MATH_AVX2
// Eight lanes of ExpKernel, the same polynomial with FMA.
MUGL_AVX2 inline __m256 Exp8(__m256 x) {
  x = _mm256_min_ps(_mm256_max_ps(x, _mm256_set1_ps(-87.0f)),
                    _mm256_set1_ps(88.0f));
  const __m256 n =
      _mm256_round_ps(_mm256_mul_ps(x, _mm256_set1_ps(1.44269504088896341f)),
                      _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  __m256 r = _mm256_fnmadd_ps(n, _mm256_set1_ps(0.693359375f), x);
  r = _mm256_fnmadd_ps(n, _mm256_set1_ps(-2.12194440e-4f), r);
  __m256 p = _mm256_set1_ps(1.0f / 720.0f);
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.0f / 120.0f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.0f / 24.0f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.0f / 6.0f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(0.5f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.0f));
  p = _mm256_fmadd_ps(p, r, _mm256_set1_ps(1.0f));
  const __m256i bits = _mm256_slli_epi32(
      _mm256_add_epi32(_mm256_cvtps_epi32(n), _mm256_set1_epi32(127)), 23);
  return _mm256_mul_ps(p, _mm256_castsi256_ps(bits));
}

// 1 / d by the hardware estimate and one Newton step (relative error about
// 1e-7, like a division's rounding), d >= 1.
MUGL_AVX2 inline __m256 Reciprocal8(__m256 d) {
  const __m256 estimate = _mm256_rcp_ps(d);
  return _mm256_mul_ps(estimate,
                       _mm256_fnmadd_ps(d, estimate, _mm256_set1_ps(2.0f)));
}

MUGL_AVX2 inline __m256 Sigmoid8(__m256 x) {
  const __m256 e = Exp8(_mm256_sub_ps(_mm256_setzero_ps(), x));
  return Reciprocal8(_mm256_add_ps(_mm256_set1_ps(1.0f), e));
}

MUGL_AVX2 inline __m256 Swish8(__m256 x) {
  return _mm256_mul_ps(x, Sigmoid8(x));
}

// The last n % 8 elements through the same 8-lane kernel as the others (so
// an element's bytes do not depend on where in its array it falls): `tail`
// elements copied into a zero-padded lane block and back.
struct Lanes {
  // The tail's first `tail` elements, the rest zero.
  alignas(32) float v[8] = {};
  Lanes(const float* x, size_t tail) {
    for (size_t i = 0; i < tail; ++i) v[i] = x[i];
  }
  MUGL_AVX2 __m256 Load() const { return _mm256_load_ps(v); }
  MUGL_AVX2 static void Store(__m256 value, float* x, size_t tail) {
    alignas(32) float out[8];
    _mm256_store_ps(out, value);
    for (size_t i = 0; i < tail; ++i) x[i] = out[i];
  }
};
#endif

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
    float y = SwishKernel(a1 * v + c1);
    y = SwishKernel(a2 * y + c2);
    out[i] = SwishKernel(y + a3 * v + c3);
  }
}

#ifdef MUGL_FAST_MATH_AVX2
MUGL_AVX2 void BiasSwishAvx2(float* x, size_t n, float bias) {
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

MUGL_AVX2 void ResidualSwishAvx2(float* y, const float* s, size_t n,
                                 float bias_y, float bias_s) {
  size_t i = 0;
  const __m256 by = _mm256_set1_ps(bias_y), bs = _mm256_set1_ps(bias_s);
  for (; i + 8 <= n; i += 8) {
    const __m256 inner = Swish8(_mm256_add_ps(_mm256_loadu_ps(y + i), by));
    const __m256 sum =
        _mm256_add_ps(_mm256_add_ps(inner, _mm256_loadu_ps(s + i)), bs);
    _mm256_storeu_ps(y + i, Swish8(sum));
  }
  if (i < n) {
    const size_t tail = n - i;
    const __m256 inner = Swish8(_mm256_add_ps(Lanes(y + i, tail).Load(), by));
    const __m256 sum =
        _mm256_add_ps(_mm256_add_ps(inner, Lanes(s + i, tail).Load()), bs);
    Lanes::Store(Swish8(sum), y + i, tail);
  }
}

MUGL_AVX2 void ScalarResidualBlockAvx2(const float* x, float* out, size_t n,
                                       float a1, float c1, float a2, float c2,
                                       float a3, float c3) {
  size_t i = 0;
  const __m256 va1 = _mm256_set1_ps(a1), vc1 = _mm256_set1_ps(c1),
               va2 = _mm256_set1_ps(a2), vc2 = _mm256_set1_ps(c2),
               va3 = _mm256_set1_ps(a3), vc3 = _mm256_set1_ps(c3);
  for (; i + 8 <= n; i += 8) {
    const __m256 v = _mm256_loadu_ps(x + i);
    __m256 y = Swish8(_mm256_fmadd_ps(va1, v, vc1));
    y = Swish8(_mm256_fmadd_ps(va2, y, vc2));
    const __m256 shortcut = _mm256_fmadd_ps(va3, v, vc3);
    _mm256_storeu_ps(out + i, Swish8(_mm256_add_ps(y, shortcut)));
  }
  if (i < n) {
    const size_t tail = n - i;
    const __m256 v = Lanes(x + i, tail).Load();
    __m256 y = Swish8(_mm256_fmadd_ps(va1, v, vc1));
    y = Swish8(_mm256_fmadd_ps(va2, y, vc2));
    const __m256 shortcut = _mm256_fmadd_ps(va3, v, vc3);
    Lanes::Store(Swish8(_mm256_add_ps(y, shortcut)), out + i, tail);
  }
}

#endif

}  // namespace

float FastExp(float x) { return ExpKernel(x); }

float FastSigmoid(float x) { return 1.0f / (1.0f + ExpKernel(-x)); }

void BiasSwish(float* x, size_t n, float bias) {
#ifdef MUGL_FAST_MATH_AVX2
  if (CpuHasAvx2Fma()) {
    BiasSwishAvx2(x, n, bias);
    return;
  }
#endif
  BiasSwishScalar(x, n, bias);
}

void ResidualSwish(float* y, const float* s, size_t n, float bias_y,
                   float bias_s) {
#ifdef MUGL_FAST_MATH_AVX2
  if (CpuHasAvx2Fma()) {
    ResidualSwishAvx2(y, s, n, bias_y, bias_s);
    return;
  }
#endif
  ResidualSwishScalar(y, s, n, bias_y, bias_s);
}

void ScalarResidualBlock(const float* x, float* out, size_t n, float a1,
                         float c1, float a2, float c2, float a3, float c3) {
#ifdef MUGL_FAST_MATH_AVX2
  if (CpuHasAvx2Fma()) {
    ScalarResidualBlockAvx2(x, out, n, a1, c1, a2, c2, a3, c3);
    return;
  }
#endif
  ScalarResidualBlockScalar(x, out, n, a1, c1, a2, c2, a3, c3);
}

void SigmoidArray(const float* x, float* y, size_t n) {
  for (size_t i = 0; i < n; ++i) y[i] = 1.0f / (1.0f + ExpKernel(-x[i]));
}

}  // namespace mugl
