#include "model/fast_math.h"

#include <cmath>
#include <cstdint>
#include <cstring>

namespace mugl {
namespace {

// Branch-free exp so that the loops below vectorise: x = n ln2 + r with
// |r| <= ln2 / 2, exp(r) by its degree-6 Taylor polynomial (truncation error
// < 1.2e-7 relative), 2^n by building the float's exponent bits.
inline float ExpKernel(float x) {
  x = x < -87.0f ? -87.0f : x;
  x = x > 88.0f ? 88.0f : x;
  const float n = std::floor(x * 1.44269504088896341f + 0.5f);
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

}  // namespace

float FastExp(float x) { return ExpKernel(x); }

float FastSigmoid(float x) { return 1.0f / (1.0f + ExpKernel(-x)); }

void BiasSwish(float* x, size_t n, float bias) {
  for (size_t i = 0; i < n; ++i) x[i] = SwishKernel(x[i] + bias);
}

void ResidualSwish(float* y, const float* s, size_t n, float bias_y,
                   float bias_s) {
  for (size_t i = 0; i < n; ++i) {
    y[i] = SwishKernel(SwishKernel(y[i] + bias_y) + s[i] + bias_s);
  }
}

void ScalarResidualBlock(const float* x, float* out, size_t n, float a1,
                         float c1, float a2, float c2, float a3, float c3) {
  for (size_t i = 0; i < n; ++i) {
    const float v = x[i];
    float y = SwishKernel(a1 * v + c1);
    y = SwishKernel(a2 * y + c2);
    out[i] = SwishKernel(y + a3 * v + c3);
  }
}

void SigmoidArray(const float* x, float* y, size_t n) {
  for (size_t i = 0; i < n; ++i) y[i] = 1.0f / (1.0f + ExpKernel(-x[i]));
}

}  // namespace mugl
