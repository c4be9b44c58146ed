// Standard normals by the Box-Muller transform, many at a time, with this
// project's own double-precision logarithm, sine and cosine (the algorithms
// of fdlibm: the log's reduction to [sqrt(2)/2, sqrt(2)) and its degree-14
// polynomial, Cody-Waite reduction by pi/2 in three parts and the sin and
// cos kernels on [-pi/4, pi/4]; each within 1 ulp of the true value). Every
// vector unit (scalar, AVX2, AVX-512, chosen by ActiveVectorIsa) performs
// each element's operations in the same order, so a latent's bytes are the
// same on every CPU; glibc's log and sincos, which these replace, pick
// FMA or non-FMA variants by CPU and are not promised to agree.
//
// Who may call it: CounterRng (the latents' normals) and tests. Pure
// functions; thread-safe.
#ifndef MUGL_MODEL_FAST_NORMAL_H_
#define MUGL_MODEL_FAST_NORMAL_H_

namespace mugl {

// For each i < pairs, with u1[i] and u2[i] in (0, 1):
//   radius = sqrt(-2 log u1[i]), angle = 2 pi u2[i] (2 pi as a double),
//   out[2 i] = radius cos(angle), out[2 i + 1] = radius sin(angle).
// Inputs outside (0, 1) (zero, negative, subnormal, not finite) are not
// supported: CounterRng::UniformOpen never makes them.
void BoxMullerBatch(const double* u1, const double* u2, int pairs, double* out);

// log(x[i]) for x[i] in (0, 1) (normal numbers), as BoxMullerBatch computes
// it; for tests.
void LogBatch(const double* x, int n, double* out);

// sin and cos of angle[i] in [0, 2 pi], as BoxMullerBatch computes them;
// for tests.
void SinCosBatch(const double* angle, int n, double* sin_out, double* cos_out);

}  // namespace mugl

#endif  // MUGL_MODEL_FAST_NORMAL_H_
