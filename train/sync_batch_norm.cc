#include "train/sync_batch_norm.h"

#include <cstdint>
#include <vector>

namespace mugl {
namespace {

class AllReduceFunction : public torch::autograd::Function<AllReduceFunction> {
 public:
  static torch::Tensor forward(torch::autograd::AutogradContext* ctx,
                               const torch::Tensor& x, int64_t sync) {
    ctx->saved_data["sync"] = sync;
    torch::Tensor out = x.detach().clone().contiguous();
    reinterpret_cast<BatchNormSync*>(sync)->AllReduceSum(out);
    return out;
  }

  static torch::autograd::variable_list backward(
      torch::autograd::AutogradContext* ctx,
      torch::autograd::variable_list grads) {
    auto* sync =
        reinterpret_cast<BatchNormSync*>(ctx->saved_data["sync"].toInt());
    torch::Tensor g = grads[0].clone().contiguous();
    sync->AllReduceSum(g);
    return {g, torch::Tensor()};
  }
};

}  // namespace

torch::Tensor AllReduceSumAutograd(const torch::Tensor& x,
                                   BatchNormSync& sync) {
  return AllReduceFunction::apply(x, reinterpret_cast<int64_t>(&sync));
}

torch::Tensor SyncBatchNorm2d(torch::nn::BatchNorm2dImpl& bn,
                              const torch::Tensor& x, BatchNormSync& sync) {
  const int64_t c = x.size(1);
  const double local_count = static_cast<double>(x.numel() / c);
  const torch::Tensor xd = x.to(torch::kFloat64);
  // Every axis but the channels'; the per-channel view of a statistic.
  std::vector<int64_t> axes = {0};
  std::vector<int64_t> shape = {1, c};
  for (int64_t d = 2; d < x.dim(); ++d) {
    axes.push_back(d);
    shape.push_back(1);
  }
  // [count, sum (C), sum of squares (C)], summed over the ranks.
  torch::Tensor stats = torch::cat(
      {torch::full({1}, local_count, xd.options().requires_grad(false)),
       xd.sum(axes), (xd * xd).sum(axes)});
  torch::Tensor global = AllReduceSumAutograd(stats, sync);
  const double n = global[0].item<double>();
  torch::Tensor mean = global.slice(0, 1, 1 + c) / n;
  torch::Tensor var = (global.slice(0, 1 + c, 1 + 2 * c) / n - mean * mean)
                          .clamp_min(0.0);  // biased
  torch::Tensor invstd = (var + bn.options.eps()).rsqrt();
  // y = x * scale + shift, per channel.
  torch::Tensor scale = invstd * bn.weight.to(torch::kFloat64);
  torch::Tensor shift = bn.bias.to(torch::kFloat64) - mean * scale;
  torch::Tensor y = torch::addcmul(shift.to(x.scalar_type()).view(shape), x,
                                   scale.to(x.scalar_type()).view(shape));
  {
    torch::NoGradGuard no_grad;
    const double m = bn.options.momentum().value();
    const double unbiased = n > 1 ? n / (n - 1) : 1.0;
    torch::Tensor rm =
        bn.running_mean.to(torch::kFloat64) * (1 - m) + mean.detach() * m;
    torch::Tensor rv = bn.running_var.to(torch::kFloat64) * (1 - m) +
                       var.detach() * (unbiased * m);
    bn.running_mean.copy_(rm);
    bn.running_var.copy_(rv);
  }
  return y;
}

}  // namespace mugl
