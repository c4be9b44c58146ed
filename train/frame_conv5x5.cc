#include "train/frame_conv5x5.h"

#include <ATen/Dispatch.h>
#include <ATen/Parallel.h>

#include <vector>

namespace mugl {
namespace {

constexpr int kK = 5;
constexpr int kMaxOut = 4;

struct Dims {
  int64_t m, h, w, oh, ow;
  int outs;
};

// Images are at most this tall and wide (the encoder's are 48 x 6).
constexpr int kMaxSide = 64;

// Frame m's image, column by column (col[x * h + y] = img[y, x]), so that
// consecutive output rows are consecutive in memory and the loops over
// them vectorise.
template <typename T>
void Columns(const Dims& d, const T* img, T* col) {
  for (int64_t y = 0; y < d.h; ++y) {
    for (int64_t x = 0; x < d.w; ++x) col[x * d.h + y] = img[y * d.w + x];
  }
}

template <typename T>
void Forward(const Dims& d, const T* x, const T* wt, const T* b, T* out) {
  at::parallel_for(0, d.m, 64, [&](int64_t begin, int64_t end) {
    T col[kMaxSide * kMaxSide];
    T acc[kMaxSide];
    for (int64_t i = begin; i < end; ++i) {
      Columns(d, x + i * d.h * d.w, col);
      for (int o = 0; o < d.outs; ++o) {
        const T* k = wt + o * kK * kK;
        T* dst = out + (o * d.m + i) * d.oh * d.ow;
        for (int64_t c = 0; c < d.ow; ++c) {
          for (int64_t r = 0; r < d.oh; ++r) acc[r] = b[o];
          for (int a = 0; a < kK; ++a) {
            for (int e = 0; e < kK; ++e) {
              const T w = k[a * kK + e];
              const T* src = col + (c + e) * d.h + a;
              for (int64_t r = 0; r < d.oh; ++r) acc[r] += w * src[r];
            }
          }
          for (int64_t r = 0; r < d.oh; ++r) dst[r * d.ow + c] = acc[r];
        }
      }
    }
  });
}

// sum_r g[r] * s[r] with four independent partial sums (vectorisable
// without reassociating one running sum).
template <typename T>
T Dot(const T* g, const T* s, int64_t n) {
  T p[4] = {0, 0, 0, 0};
  int64_t r = 0;
  for (; r + 4 <= n; r += 4) {
    for (int l = 0; l < 4; ++l) p[l] += g[r + l] * s[r + l];
  }
  for (; r < n; ++r) p[0] += g[r] * s[r];
  return (p[0] + p[1]) + (p[2] + p[3]);
}

// Gradients of the weights (O, 25) and biases (O), summed over frames in
// double per thread chunk, then over chunks in chunk order (deterministic
// for a given input, whatever the thread count).
template <typename T>
void Backward(const Dims& d, const T* x, const T* g, T* gw, T* gb) {
  constexpr int64_t kChunk = 256;
  const int64_t chunks = (d.m + kChunk - 1) / kChunk;
  const int per = kMaxOut * (kK * kK + 1);
  std::vector<double> partial(static_cast<size_t>(chunks) * per, 0.0);
  at::parallel_for(0, chunks, 1, [&](int64_t cb, int64_t ce) {
    T col[kMaxSide * kMaxSide];
    T grow[kMaxSide];
    for (int64_t chunk = cb; chunk < ce; ++chunk) {
      double* acc = partial.data() + chunk * per;
      const int64_t end = std::min(d.m, (chunk + 1) * kChunk);
      T kw[kMaxOut][kK * kK] = {};
      T kb[kMaxOut] = {};
      for (int64_t i = chunk * kChunk; i < end; ++i) {
        Columns(d, x + i * d.h * d.w, col);
        for (int o = 0; o < d.outs; ++o) {
          const T* go = g + (o * d.m + i) * d.oh * d.ow;
          for (int64_t c = 0; c < d.ow; ++c) {
            for (int64_t r = 0; r < d.oh; ++r) grow[r] = go[r * d.ow + c];
            T sum = 0;
            for (int64_t r = 0; r < d.oh; ++r) sum += grow[r];
            kb[o] += sum;
            for (int a = 0; a < kK; ++a) {
              for (int e = 0; e < kK; ++e) {
                kw[o][a * kK + e] += Dot(grow, col + (c + e) * d.h + a, d.oh);
              }
            }
          }
        }
      }
      for (int o = 0; o < d.outs; ++o) {
        for (int k = 0; k < kK * kK; ++k) acc[o * kK * kK + k] = kw[o][k];
        acc[kMaxOut * kK * kK + o] = kb[o];
      }
    }
  });
  for (int k = 0; k < d.outs * kK * kK; ++k) {
    double s = 0;
    for (int64_t c = 0; c < chunks; ++c) s += partial[c * per + k];
    gw[k] = static_cast<T>(s);
  }
  for (int o = 0; o < d.outs; ++o) {
    double s = 0;
    for (int64_t c = 0; c < chunks; ++c) {
      s += partial[c * per + kMaxOut * kK * kK + o];
    }
    gb[o] = static_cast<T>(s);
  }
}

Dims DimsOf(const torch::Tensor& images, int outs) {
  Dims d;
  d.m = images.size(0);
  d.h = images.size(1);
  d.w = images.size(2);
  d.oh = d.h - kK + 1;
  d.ow = d.w - kK + 1;
  d.outs = outs;
  return d;
}

class FrameConvFunction : public torch::autograd::Function<FrameConvFunction> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx,
                               const torch::Tensor& images,
                               const torch::Tensor& weight,
                               const torch::Tensor& bias) {
    torch::Tensor x = images.contiguous();
    torch::Tensor w = weight.contiguous();
    torch::Tensor b = bias.contiguous();
    const Dims d = DimsOf(x, static_cast<int>(w.size(0)));
    torch::Tensor out = torch::empty({d.outs, d.m, d.oh, d.ow}, x.options());
    AT_DISPATCH_FLOATING_TYPES(x.scalar_type(), "FrameConv5x5", [&] {
      Forward<scalar_t>(d, x.data_ptr<scalar_t>(), w.data_ptr<scalar_t>(),
                        b.data_ptr<scalar_t>(), out.data_ptr<scalar_t>());
    });
    ctx->save_for_backward({x});
    ctx->saved_data["outs"] = static_cast<int64_t>(d.outs);
    return out;
  }

  static torch::autograd::variable_list backward(
      torch::autograd::AutogradContext* ctx,
      torch::autograd::variable_list grads) {
    const torch::Tensor x = ctx->get_saved_variables()[0];
    const int outs = static_cast<int>(ctx->saved_data["outs"].toInt());
    const Dims d = DimsOf(x, outs);
    torch::Tensor g = grads[0].contiguous();
    torch::Tensor gw = torch::empty({outs, 1, kK, kK}, x.options());
    torch::Tensor gb = torch::empty({outs}, x.options());
    AT_DISPATCH_FLOATING_TYPES(x.scalar_type(), "FrameConv5x5", [&] {
      Backward<scalar_t>(d, x.data_ptr<scalar_t>(), g.data_ptr<scalar_t>(),
                         gw.data_ptr<scalar_t>(), gb.data_ptr<scalar_t>());
    });
    return {torch::Tensor(), gw, gb};
  }
};

}  // namespace

torch::Tensor FrameConv5x5(const torch::Tensor& images,
                           const torch::Tensor& weight,
                           const torch::Tensor& bias) {
  TORCH_CHECK(images.dim() == 3 && images.size(1) >= kK && images.size(2) >= kK,
              "FrameConv5x5: images must be (M, H >= 5, W >= 5), got ",
              images.sizes());
  TORCH_CHECK(!images.requires_grad(),
              "FrameConv5x5: the images must not need a gradient");
  TORCH_CHECK(
      weight.dim() == 4 && weight.size(0) >= 1 && weight.size(0) <= kMaxOut &&
          weight.size(1) == 1 && weight.size(2) == kK && weight.size(3) == kK,
      "FrameConv5x5: weight must be (O <= 4, 1, 5, 5), got ", weight.sizes());
  TORCH_CHECK(bias.dim() == 1 && bias.size(0) == weight.size(0),
              "FrameConv5x5: bias must be (O)");
  TORCH_CHECK(images.scalar_type() == weight.scalar_type() &&
                  bias.scalar_type() == weight.scalar_type(),
              "FrameConv5x5: images, weight and bias must share a type");
  return FrameConvFunction::apply(images, weight, bias);
}

}  // namespace mugl
