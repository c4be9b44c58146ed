// The differentiable forward kinematics of training
// (model/kinematics_torch.h) against the plain one of motion/kinematics.h,
// and both against the published reference joints.
#include "model/kinematics_torch.h"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <random>
#include <vector>

#include "gtest/gtest.h"
#include "model/rotation_torch.h"
#include "motion/kinematics.h"
#include "tests/common/test_skeleton.h"

namespace mugl {
namespace {

using ::mugl::testing::kSharedDir;
using ::mugl::testing::MuglParents;
using ::mugl::testing::RandomRotmats;
using ::mugl::testing::ReadRestPose;
using ::mugl::testing::TestSkeleton;

TEST(KinematicsTorchTest, MatchesRaw) {
  const Skeleton skeleton = TestSkeleton();
  std::mt19937 rng(3);
  const int n = 6;
  std::vector<float> r(n * 24 * 9);
  RandomRotmats(rng, n * 24, r.data());
  const torch::Tensor rotmats =
      torch::from_blob(r.data(), {n, 24, 3, 3}, torch::kFloat32).clone();
  const torch::Tensor rest =
      torch::from_blob(const_cast<float*>(skeleton.rest_pose.data()), {24, 3},
                       torch::kFloat32)
          .clone();
  for (const torch::Tensor& rest_arg :
       {rest, rest.unsqueeze(0).expand({n, 24, 3}).contiguous()}) {
    const torch::Tensor out =
        ForwardKinematicsTorch(rotmats, rest_arg, skeleton.parents)
            .contiguous();
    ASSERT_EQ(out.sizes(), (std::vector<int64_t>{n, 24, 3}));
    const float* o = out.data_ptr<float>();
    std::vector<float> joints(72);
    for (int i = 0; i < n; ++i) {
      ForwardKinematics(skeleton, &r[i * 24 * 9], joints.data(), nullptr);
      for (int k = 0; k < 72; ++k) EXPECT_NEAR(o[i * 72 + k], joints[k], 1e-6f);
    }
  }
}

TEST(KinematicsTorchTest, IsDifferentiable) {
  const Skeleton skeleton = TestSkeleton();
  torch::manual_seed(4);
  torch::Tensor x6 =
      torch::randn({3, 24, 6}, torch::kFloat64).requires_grad_(true);
  torch::Tensor rest =
      torch::from_blob(const_cast<float*>(skeleton.rest_pose.data()), {24, 3},
                       torch::kFloat32)
          .to(torch::kFloat64)
          .requires_grad_(true);
  const torch::Tensor joints =
      ForwardKinematicsTorch(Rot6dToRotmatTorch(x6), rest, skeleton.parents);
  (joints * joints).sum().backward();
  ASSERT_TRUE(x6.grad().defined());
  ASSERT_TRUE(rest.grad().defined());
  EXPECT_GT(x6.grad().abs().sum().item<double>(), 0.0);
  // A finite-difference check on a few entries of the 6-D input.
  torch::NoGradGuard no_grad;
  const double h = 1e-6;
  for (int idx : {0, 7, 50, 100, 143}) {
    torch::Tensor xp = x6.detach().clone(), xm = x6.detach().clone();
    xp.view({-1})[idx] += h;
    xm.view({-1})[idx] -= h;
    auto loss = [&](const torch::Tensor& x) {
      torch::Tensor j = ForwardKinematicsTorch(Rot6dToRotmatTorch(x),
                                               rest.detach(), skeleton.parents);
      return (j * j).sum().item<double>();
    };
    const double numeric = (loss(xp) - loss(xm)) / (2 * h);
    EXPECT_NEAR(x6.grad().view({-1})[idx].item<double>(), numeric, 1e-5) << idx;
  }
}

TEST(KinematicsTorchTest, RejectsBadInput) {
  const torch::Tensor r = torch::eye(3).expand({2, 3, 3, 3});
  const torch::Tensor rest = torch::zeros({3, 3});
  EXPECT_NO_THROW(ForwardKinematicsTorch(r, rest, {-1, 0, 1}));
  EXPECT_THROW(ForwardKinematicsTorch(r, rest, {-1, 0}), c10::Error);
  EXPECT_THROW(ForwardKinematicsTorch(r, rest, {-1, 2, 0}), c10::Error);
  EXPECT_THROW(ForwardKinematicsTorch(r, torch::zeros({4, 3}), {-1, 0, 1}),
               c10::Error);
  EXPECT_THROW(ForwardKinematicsTorch(r, torch::zeros({5, 3, 3}), {-1, 0, 1}),
               c10::Error);
  EXPECT_THROW(
      ForwardKinematicsTorch(torch::zeros({2, 3, 9}), rest, {-1, 0, 1}),
      c10::Error);
}

// The published reference: FK of the network's 6-D output on the real rest
// pose must give the reference joints (the release's own rot6d_to_rotmat and
// batch_rigid_transform, before the trajectory is added).
TEST(KinematicsTorchTest, MatchesPublishedReferenceJoints) {
  const std::vector<float> rest = ReadRestPose();
  std::ifstream in(kSharedDir + "/golden-decode-seed1234.pt", std::ios::binary);
  if (rest.empty() || !in) {
    GTEST_SKIP() << "published files not found in " << kSharedDir;
  }
  const Skeleton skeleton = *MakeSkeleton(rest, MuglParents());
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                          std::istreambuf_iterator<char>());
  const c10::Dict<c10::IValue, c10::IValue> dict =
      torch::pickle_load(bytes).toGenericDict();
  const torch::Tensor rot6d = dict.at("rot6d").toTensor().contiguous();
  ASSERT_EQ(rot6d.sizes(), (std::vector<int64_t>{16, 64, 288}));
  const float* x = rot6d.data_ptr<float>();
  float max_raw = 0.0f, max_torch = 0.0f;
  for (int person = 0; person < 2; ++person) {
    const torch::Tensor want =
        dict.at(person == 0 ? "joints1" : "joints2").toTensor().contiguous();
    ASSERT_EQ(want.sizes(), (std::vector<int64_t>{16, 64, 24, 3}));
    const float* w = want.data_ptr<float>();
    float joints[72];
    for (int f = 0; f < 16 * 64; ++f) {
      ForwardKinematicsRot6d(skeleton, x + 288 * f + 144 * person, joints);
      for (int k = 0; k < 72; ++k) {
        max_raw = std::max(max_raw, std::fabs(joints[k] - w[72 * f + k]));
      }
    }
    const torch::Tensor six =
        rot6d.slice(2, 144 * person, 144 * (person + 1)).reshape({-1, 24, 6});
    const torch::Tensor rest_t = torch::from_blob(
        const_cast<float*>(rest.data()), {24, 3}, torch::kFloat32);
    const torch::Tensor got = ForwardKinematicsTorch(Rot6dToRotmatTorch(six),
                                                     rest_t, skeleton.parents);
    max_torch = std::max(
        max_torch, (got - want.reshape({-1, 24, 3})).abs().max().item<float>());
  }
  EXPECT_LT(max_raw, 1e-5f);
  EXPECT_LT(max_torch, 1e-5f);
  std::printf("max |error|: raw %g, torch %g\n", max_raw, max_torch);
}

}  // namespace
}  // namespace mugl
