// Vectorisable element-wise kernels for the fast inference path: exp,
// sigmoid and swish on float arrays, fused with the per-channel bias adds the
// folded network needs. Each element is computed the same way wherever it
// falls in its array (no separate tail code), so an element's bytes do not
// depend on the array's length: part of the fast path's batch invariance.
// The scalar, AVX2 and AVX-512 kernels (chosen at run time, cpu_features.h)
// perform each element's operations in the same order, so they give the
// same bytes on any x86-64 CPU.
// Pure functions on caller buffers; thread-safe.
#ifndef MUGL_MODEL_FAST_MATH_H_
#define MUGL_MODEL_FAST_MATH_H_

#include <cstddef>

namespace mugl {

// exp(x) within 2 ulp-ish (relative error < 3e-7) for x in [-87, 88];
// arguments outside are clamped. The scalar definition every kernel follows.
float FastExp(float x);
float FastSigmoid(float x);

// x[i] = swish(x[i] + bias) for i < n.
void BiasSwish(float* x, size_t n, float bias);
// out[i] = swish(swish(a[i] + bias_a) ... ) variants used by residual blocks:
// out[i] = swish(swish(y[i] + bias_y) + s[i] + bias_s), in place into y.
void ResidualSwish(float* y, const float* s, size_t n, float bias_y,
                   float bias_s);
// The one-channel 1x1 residual block, element-wise:
// y = swish(a1 x + c1); y = swish(a2 y + c2); out = swish(y + a3 x + c3).
void ScalarResidualBlock(const float* x, float* out, size_t n, float a1,
                         float c1, float a2, float c2, float a3, float c3);
// y[i] = 1 / (1 + exp(-x[i])).
void SigmoidArray(const float* x, float* y, size_t n);

}  // namespace mugl

#endif  // MUGL_MODEL_FAST_MATH_H_
