// The differentiable 6-D rotation of training (model/rotation_torch.h)
// against the plain one of motion/rotation.h.
#include "model/rotation_torch.h"

#include <torch/torch.h>

#include <cstdint>
#include <vector>

#include "gtest/gtest.h"
#include "motion/rotation.h"

namespace mugl {
namespace {

TEST(RotationTorchTest, MatchesRaw) {
  torch::manual_seed(7);
  const torch::Tensor x = torch::randn({5, 7, 6}, torch::kFloat32) * 2.0;
  const torch::Tensor r = Rot6dToRotmatTorch(x);
  ASSERT_EQ(r.sizes(), (std::vector<int64_t>{5, 7, 3, 3}));
  const torch::Tensor xc = x.contiguous();
  const torch::Tensor rc = r.contiguous();
  const float* xs = xc.data_ptr<float>();
  const float* rs = rc.data_ptr<float>();
  for (int n = 0; n < 35; ++n) {
    float raw[9];
    Rot6dToRotmat(xs + 6 * n, raw);
    for (int i = 0; i < 9; ++i) EXPECT_NEAR(rs[9 * n + i], raw[i], 1e-6f);
  }
  // Degenerate rows stay finite in torch too.
  const torch::Tensor z = Rot6dToRotmatTorch(torch::zeros({2, 6}));
  EXPECT_TRUE(torch::isfinite(z).all().item<bool>());
}

TEST(RotationTorchTest, IsDifferentiable) {
  torch::manual_seed(8);
  torch::Tensor x = torch::randn({4, 6}, torch::kFloat64).requires_grad_(true);
  const torch::Tensor r = Rot6dToRotmatTorch(x);
  r.sum().backward();
  ASSERT_TRUE(x.grad().defined());
  EXPECT_TRUE(torch::isfinite(x.grad()).all().item<bool>());
  // Central differences on one entry.
  const double h = 1e-6;
  torch::NoGradGuard no_grad;
  for (int i = 0; i < 6; ++i) {
    torch::Tensor xp = x.detach().clone(), xm = x.detach().clone();
    xp[1][i] += h;
    xm[1][i] -= h;
    const double numeric = (Rot6dToRotmatTorch(xp).sum().item<double>() -
                            Rot6dToRotmatTorch(xm).sum().item<double>()) /
                           (2 * h);
    EXPECT_NEAR(x.grad()[1][i].item<double>(), numeric, 1e-5);
  }
}

TEST(RotationTorchTest, RejectsBadShape) {
  EXPECT_THROW(Rot6dToRotmatTorch(torch::zeros({3, 5})), c10::Error);
}

}  // namespace
}  // namespace mugl
