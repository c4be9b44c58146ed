#include "model/fast_normal.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "model/cpu_features.h"

#if defined(__x86_64__)
#define MUGL_NORMAL_X86 1
#define MUGL_TARGET_AVX2 __attribute__((target("avx2")))
#define MUGL_TARGET_AVX512F __attribute__((target("avx512f")))
#endif
#define MUGL_ALWAYS_INLINE inline __attribute__((always_inline))

// Wide vector types in inlined helpers: no function with them in its
// signature is left out of line, so the ABI note does not apply.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wpsabi"
#endif

namespace mugl {
namespace {

// The kernels below are written once, over a lane type D: double (the
// scalar path) or a GCC vector of 4 or 8 doubles (compiled inside AVX2 and
// AVX-512F functions). Each element goes through the same IEEE operations
// in the same order whatever D is (no fused multiply-adds:
// -ffp-contract=off), so all paths give the same bytes.
typedef double D4 __attribute__((vector_size(32)));
typedef uint64_t U4 __attribute__((vector_size(32)));
typedef double D8 __attribute__((vector_size(64)));
typedef uint64_t U8 __attribute__((vector_size(64)));

template <typename D>
struct Lanes;

template <>
struct Lanes<double> {
  using U = uint64_t;
  static constexpr int kWidth = 1;
};
template <>
struct Lanes<D4> {
  using U = U4;
  static constexpr int kWidth = 4;
};
template <>
struct Lanes<D8> {
  using U = U8;
  static constexpr int kWidth = 8;
};

template <typename D>
MUGL_ALWAYS_INLINE D Load(const double* p) {
  D x;
  std::memcpy(&x, p, sizeof(D));
  return x;
}

template <typename D>
MUGL_ALWAYS_INLINE void Store(double* p, D x) {
  std::memcpy(p, &x, sizeof(D));
}

template <typename D, typename U = typename Lanes<D>::U>
MUGL_ALWAYS_INLINE U Bits(D x) {
  U u;
  std::memcpy(&u, &x, sizeof(D));
  return u;
}

template <typename D, typename U = typename Lanes<D>::U>
MUGL_ALWAYS_INLINE D FromBits(U u) {
  D x;
  std::memcpy(&x, &u, sizeof(D));
  return x;
}

// mask ? a : b, lane by lane (a comparison's result as the mask).
template <typename M, typename D>
MUGL_ALWAYS_INLINE D Select(M mask, D a, D b) {
  return mask ? a : b;
}

// fdlibm's log: x = 2^k (1 + f) with sqrt(2)/2 <= 1 + f < sqrt(2),
// s = f / (2 + f), log(1 + f) = f - (hfsq - s (hfsq + R(s^2))) with R
// Remez's degree-14 polynomial (error below 2^-58.45), ln 2 in two parts.
// For positive normal x.
template <typename D>
MUGL_ALWAYS_INLINE D Log(D x) {
  using U = typename Lanes<D>::U;
  constexpr double kLn2Hi = 6.93147180369123816490e-01;
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  constexpr double kLg1 = 6.666666666666735130e-01;
  constexpr double kLg2 = 3.999999999940941908e-01;
  constexpr double kLg3 = 2.857142874366239149e-01;
  constexpr double kLg4 = 2.222219843214978396e-01;
  constexpr double kLg5 = 1.818357216161805012e-01;
  constexpr double kLg6 = 1.531383769920937332e-01;
  constexpr double kLg7 = 1.479819860511658591e-01;
  const U bits = Bits(x);
  // The mantissa's high 20 bits decide whether 1 + f is m or m / 2
  // (m in [1, 2)): `half` is 0x100000 when m >= sqrt(2).
  const U high_mantissa = (bits >> 32) & 0xfffffu;
  const U half = (high_mantissa + 0x95f64u) & 0x100000u;
  const U reduced = (bits & 0x000fffffffffffffu) | ((half ^ 0x3ff00000u) << 32);
  // k + 1023 (0 .. 2046), then k as a double: 2^52 + (k + 1023) has the
  // integer in its low bits, and the subtraction is exact.
  const U biased_k = (bits >> 52) + (half >> 20);
  const D k = FromBits<D>(biased_k | 0x4330000000000000u) -
              4503599627371519.0;  // 2^52 + 1023
  const D f = FromBits<D>(reduced) - 1.0;
  const D s = f / (2.0 + f);
  const D z = s * s;
  const D w = z * z;
  const D t1 = w * (kLg2 + w * (kLg4 + w * kLg6));
  const D t2 = z * (kLg1 + w * (kLg3 + w * (kLg5 + w * kLg7)));
  const D r = t2 + t1;
  const D hfsq = 0.5 * f * f;
  return k * kLn2Hi - ((hfsq - (s * (hfsq + r) + k * kLn2Lo)) - f);
}

// sin and cos of x in [0, 2 pi]: x = n pi/2 + (y0 + y1) with |y0| <= pi/4
// by Cody and Waite's reduction with pi/2 in three parts (fdlibm's
// pio2_1, pio2_2, pio2_2t: 33 + 33 + 53 bits, so n pio2_1 and n pio2_2 are
// exact), then fdlibm's kernels on [-pi/4, pi/4] with the tail y1, and the
// quadrant n mod 4.
template <typename D>
MUGL_ALWAYS_INLINE void SinCos(D x, D* sin_out, D* cos_out) {
  using U = typename Lanes<D>::U;
  constexpr double kInvPio2 = 6.36619772367581382433e-01;
  constexpr double kPio2_1 = 1.57079632673412561417e+00;
  constexpr double kPio2_2 = 6.07710050630396597660e-11;
  constexpr double kPio2_2t = 2.02226624879595063154e-21;
  constexpr double kRound = 6755399441055744.0;  // 1.5 * 2^52
  constexpr double kS1 = -1.66666666666666324348e-01;
  constexpr double kS2 = 8.33333333332248946124e-03;
  constexpr double kS3 = -1.98412698298579493134e-04;
  constexpr double kS4 = 2.75573137070700676789e-06;
  constexpr double kS5 = -2.50507602534068634195e-08;
  constexpr double kS6 = 1.58969099521155010221e-10;
  constexpr double kC1 = 4.16666666666666019037e-02;
  constexpr double kC2 = -1.38888888888741095749e-03;
  constexpr double kC3 = 2.48015872894767294178e-05;
  constexpr double kC4 = -2.75573143513906633035e-07;
  constexpr double kC5 = 2.08757232129817482790e-09;
  constexpr double kC6 = -1.13596475577881948265e-11;
  // n = round-to-nearest-even(x 2/pi), in the low bits of `rounded`.
  const D rounded = x * kInvPio2 + kRound;
  const D n = rounded - kRound;
  const U quadrant = Bits(rounded) & 3u;
  const D r1 = x - n * kPio2_1;
  const D w1 = n * kPio2_2;
  const D r2 = r1 - w1;
  const D w2 = n * kPio2_2t - ((r1 - r2) - w1);
  const D y0 = r2 - w2;
  const D y1 = (r2 - y0) - w2;

  const D z = y0 * y0;
  const D w = z * z;
  // sin(y0 + y1)
  const D rs = kS2 + z * (kS3 + z * kS4) + z * w * (kS5 + z * kS6);
  const D v = z * y0;
  const D sine = y0 - ((z * (0.5 * y1 - v * rs) - y1) - v * kS1);
  // cos(y0 + y1)
  const D rc =
      z * (kC1 + z * (kC2 + z * kC3)) + w * w * (kC4 + z * (kC5 + z * kC6));
  const D hz = 0.5 * z;
  const D one_minus_hz = 1.0 - hz;
  const D cosine =
      one_minus_hz + (((1.0 - one_minus_hz) - hz) + (z * rc - y0 * y1));

  // Quadrants 1 and 3 swap sine and cosine; sin is negative in 2 and 3,
  // cos in 1 and 2.
  const auto swap = (quadrant & 1u) != 0u;
  const D s = Select(swap, cosine, sine);
  const D c = Select(swap, sine, cosine);
  *sin_out = Select((quadrant & 2u) != 0u, -s, s);
  *cos_out = Select(((quadrant + 1u) & 2u) != 0u, -c, c);
}

// sqrt lane by lane (IEEE, correctly rounded on every path).
MUGL_ALWAYS_INLINE double Sqrt(double x) { return std::sqrt(x); }
template <typename D>
MUGL_ALWAYS_INLINE D Sqrt(D x) {
  for (int k = 0; k < Lanes<D>::kWidth; ++k) x[k] = std::sqrt(x[k]);
  return x;
}

// The loops take `kWidth` items at a time; the last block is padded with a
// value every kernel accepts and only its first `m` items are stored. (No
// lambdas here: a lambda's body would be a function of its own, compiled
// without the caller's vector target.)
template <typename D>
MUGL_ALWAYS_INLINE void Gather(const double* p, int m, double pad,
                               double* lanes) {
  for (int k = 0; k < Lanes<D>::kWidth; ++k) lanes[k] = k < m ? p[k] : pad;
}

template <typename D>
MUGL_ALWAYS_INLINE void BoxMullerLoop(const double* u1, const double* u2,
                                      int pairs, double* out) {
  constexpr int kWidth = Lanes<D>::kWidth;
  constexpr double kTwoPi = 6.283185307179586476925286766559;
  for (int i = 0; i < pairs; i += kWidth) {
    const int m = std::min(kWidth, pairs - i);
    alignas(64) double a[kWidth], b[kWidth], c[kWidth], s[kWidth];
    Gather<D>(u1 + i, m, 0.5, a);
    Gather<D>(u2 + i, m, 0.5, b);
    const D radius = Sqrt(-2.0 * Log(Load<D>(a)));
    D sine, cosine;
    SinCos(kTwoPi * Load<D>(b), &sine, &cosine);
    Store(c, radius * cosine);
    Store(s, radius * sine);
    for (int k = 0; k < m; ++k) {
      out[2 * (i + k)] = c[k];
      out[2 * (i + k) + 1] = s[k];
    }
  }
}

template <typename D>
MUGL_ALWAYS_INLINE void LogLoop(const double* x, int n, double* out) {
  constexpr int kWidth = Lanes<D>::kWidth;
  for (int i = 0; i < n; i += kWidth) {
    const int m = std::min(kWidth, n - i);
    alignas(64) double a[kWidth];
    Gather<D>(x + i, m, 0.5, a);
    Store(a, Log(Load<D>(a)));
    for (int k = 0; k < m; ++k) out[i + k] = a[k];
  }
}

template <typename D>
MUGL_ALWAYS_INLINE void SinCosLoop(const double* x, int n, double* sin_out,
                                   double* cos_out) {
  constexpr int kWidth = Lanes<D>::kWidth;
  for (int i = 0; i < n; i += kWidth) {
    const int m = std::min(kWidth, n - i);
    alignas(64) double a[kWidth], c[kWidth];
    Gather<D>(x + i, m, 0.0, a);
    D sine, cosine;
    SinCos(Load<D>(a), &sine, &cosine);
    Store(a, sine);
    Store(c, cosine);
    for (int k = 0; k < m; ++k) {
      sin_out[i + k] = a[k];
      cos_out[i + k] = c[k];
    }
  }
}

#ifdef MUGL_NORMAL_X86
MUGL_TARGET_AVX2 void BoxMullerAvx2(const double* u1, const double* u2,
                                    int pairs, double* out) {
  BoxMullerLoop<D4>(u1, u2, pairs, out);
}
MUGL_TARGET_AVX512F void BoxMullerAvx512(const double* u1, const double* u2,
                                         int pairs, double* out) {
  BoxMullerLoop<D8>(u1, u2, pairs, out);
}
MUGL_TARGET_AVX2 void LogAvx2(const double* x, int n, double* out) {
  LogLoop<D4>(x, n, out);
}
MUGL_TARGET_AVX512F void LogAvx512(const double* x, int n, double* out) {
  LogLoop<D8>(x, n, out);
}
MUGL_TARGET_AVX2 void SinCosAvx2(const double* x, int n, double* s, double* c) {
  SinCosLoop<D4>(x, n, s, c);
}
MUGL_TARGET_AVX512F void SinCosAvx512(const double* x, int n, double* s,
                                      double* c) {
  SinCosLoop<D8>(x, n, s, c);
}
#endif

}  // namespace

void BoxMullerBatch(const double* u1, const double* u2, int pairs,
                    double* out) {
#ifdef MUGL_NORMAL_X86
  switch (ActiveVectorIsa()) {
    case VectorIsa::kAvx512:
      return BoxMullerAvx512(u1, u2, pairs, out);
    case VectorIsa::kAvx2Fma:
      return BoxMullerAvx2(u1, u2, pairs, out);
    case VectorIsa::kScalar:
      break;
  }
#endif
  BoxMullerLoop<double>(u1, u2, pairs, out);
}

void LogBatch(const double* x, int n, double* out) {
#ifdef MUGL_NORMAL_X86
  switch (ActiveVectorIsa()) {
    case VectorIsa::kAvx512:
      return LogAvx512(x, n, out);
    case VectorIsa::kAvx2Fma:
      return LogAvx2(x, n, out);
    case VectorIsa::kScalar:
      break;
  }
#endif
  LogLoop<double>(x, n, out);
}

void SinCosBatch(const double* angle, int n, double* sin_out, double* cos_out) {
#ifdef MUGL_NORMAL_X86
  switch (ActiveVectorIsa()) {
    case VectorIsa::kAvx512:
      return SinCosAvx512(angle, n, sin_out, cos_out);
    case VectorIsa::kAvx2Fma:
      return SinCosAvx2(angle, n, sin_out, cos_out);
    case VectorIsa::kScalar:
      break;
  }
#endif
  SinCosLoop<double>(angle, n, sin_out, cos_out);
}

}  // namespace mugl
