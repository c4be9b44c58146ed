// EstimateBatchNormStatistics: every BatchNorm2d's running statistics become
// the plain average of the batches' own statistics (what each batch alone
// gives with momentum 1), the momenta are put back, also when the forward
// throws, and zero batches leave the module alone.
#include "train/batch_norm_statistics.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <stdexcept>
#include <vector>

namespace mugl {
namespace {

struct TwoNormsImpl : torch::nn::Module {
  TwoNormsImpl()
      : conv1(register_module("conv1", torch::nn::Conv2d(3, 4, 3))),
        bn1(register_module("bn1", torch::nn::BatchNorm2d(4))),
        conv2(register_module("conv2", torch::nn::Conv2d(4, 5, 1))),
        bn2(register_module("bn2", torch::nn::BatchNorm2d(5))) {}
  torch::Tensor forward(const torch::Tensor& x) {
    return bn2(conv2(torch::relu(bn1(conv1(x)))));
  }
  torch::nn::Conv2d conv1;
  torch::nn::BatchNorm2d bn1;
  torch::nn::Conv2d conv2;
  torch::nn::BatchNorm2d bn2;
};
TORCH_MODULE(TwoNorms);

std::vector<torch::Tensor> Batches() {
  torch::manual_seed(5);
  std::vector<torch::Tensor> batches;
  // Different sizes and scales, so that the average is not the pooled one.
  for (int k = 0; k < 4; ++k) {
    batches.push_back(torch::randn({3 + 2 * k, 3, 6, 6}) * (1.0 + k) + k);
  }
  return batches;
}

TEST(BatchNormStatisticsTest, RunningStatisticsAreTheBatchesAverage) {
  TwoNorms net;
  net->train();
  const std::vector<torch::Tensor> batches = Batches();
  // Each batch alone: reset, momentum 1, one forward.
  std::vector<torch::Tensor> mean1, var1, mean2, var2;
  for (const torch::Tensor& x : batches) {
    TwoNorms alone;
    torch::NoGradGuard no_grad;
    for (size_t i = 0; i < net->parameters().size(); ++i) {
      alone->parameters()[i].copy_(net->parameters()[i]);
    }
    alone->bn1->options.momentum(1.0);
    alone->bn2->options.momentum(1.0);
    alone->train();
    alone->forward(x);
    mean1.push_back(alone->bn1->running_mean.clone());
    var1.push_back(alone->bn1->running_var.clone());
    mean2.push_back(alone->bn2->running_mean.clone());
    var2.push_back(alone->bn2->running_var.clone());
  }
  // Statistics from before the pass must not survive it.
  {
    torch::NoGradGuard no_grad;
    net->bn1->running_mean.fill_(100.0);
    net->bn2->running_var.fill_(100.0);
  }
  const int layers = EstimateBatchNormStatistics(
      *net, static_cast<int>(batches.size()), [&](int k) {
        torch::NoGradGuard no_grad;
        net->forward(batches[k]);
      });
  EXPECT_EQ(layers, 2);
  auto average = [](const std::vector<torch::Tensor>& v) {
    return torch::stack(v).mean(0);
  };
  EXPECT_TRUE(
      torch::allclose(net->bn1->running_mean, average(mean1), 1e-5, 1e-6));
  EXPECT_TRUE(
      torch::allclose(net->bn1->running_var, average(var1), 1e-5, 1e-6));
  EXPECT_TRUE(
      torch::allclose(net->bn2->running_mean, average(mean2), 1e-5, 1e-6));
  EXPECT_TRUE(
      torch::allclose(net->bn2->running_var, average(var2), 1e-5, 1e-6));
  EXPECT_EQ(net->bn1->num_batches_tracked.item<int64_t>(), 4);
  EXPECT_EQ(net->bn1->options.momentum().value(), 0.1);
  EXPECT_EQ(net->bn2->options.momentum().value(), 0.1);
}

TEST(BatchNormStatisticsTest, ZeroBatchesChangeNothingAndAThrowRestores) {
  TwoNorms net;
  net->train();
  const std::vector<torch::Tensor> batches = Batches();
  net->forward(batches[0]);
  const torch::Tensor before = net->bn1->running_mean.clone();
  int calls = 0;
  EXPECT_EQ(EstimateBatchNormStatistics(*net, 0, [&](int) { ++calls; }), 2);
  EXPECT_EQ(calls, 0);
  EXPECT_TRUE(torch::equal(net->bn1->running_mean, before));

  EXPECT_THROW(EstimateBatchNormStatistics(*net, 3,
                                           [&](int k) {
                                             if (k == 1) {
                                               throw std::runtime_error("x");
                                             }
                                             net->forward(batches[k]);
                                           }),
               std::runtime_error);
  EXPECT_EQ(net->bn1->options.momentum().value(), 0.1);
  EXPECT_EQ(net->bn2->options.momentum().value(), 0.1);
}

}  // namespace
}  // namespace mugl
