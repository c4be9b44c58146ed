#include "model/kinematics.h"

#include <torch/torch.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "gtest/gtest.h"
#include "model/kinematics_torch.h"
#include "model/rotation.h"
#include "model/rotation_torch.h"

namespace mugl {
namespace {

const std::string kSharedDir = MUGL_SHARED_DIR;

std::vector<int> MuglParents() {
  return std::vector<int>(kMuglParents, kMuglParents + kMuglNumJoints);
}

// skeleton.npy: a 128-byte header, then 24 x 3 little-endian float64. Empty if
// the file is absent.
std::vector<float> ReadRestPose() {
  std::ifstream in(kSharedDir + "/skeleton.npy", std::ios::binary);
  if (!in) return {};
  std::string bytes((std::istreambuf_iterator<char>(in)),
                    std::istreambuf_iterator<char>());
  if (bytes.size() != 128 + 72 * 8 ||
      bytes.find("'<f8'") == std::string::npos ||
      bytes.find("(24, 3)") == std::string::npos) {
    ADD_FAILURE() << "unexpected skeleton.npy layout";
    return {};
  }
  std::vector<float> rest(72);
  for (int i = 0; i < 72; ++i) {
    double v;
    std::memcpy(&v, bytes.data() + 128 + 8 * i, 8);
    rest[i] = static_cast<float>(v);
  }
  return rest;
}

// The real skeleton, or a synthetic one with the same tree if the file is
// absent (so the property tests run everywhere).
Skeleton TestSkeleton() {
  std::vector<float> rest = ReadRestPose();
  if (rest.empty()) {
    std::mt19937 rng(99);
    std::uniform_real_distribution<float> u(-0.5f, 0.5f);
    rest.resize(72);
    for (float& v : rest) v = u(rng);
  }
  return *MakeSkeleton(rest, MuglParents());
}

void RandomRotmats(std::mt19937& rng, int count, float* r9) {
  std::normal_distribution<float> normal;
  for (int i = 0; i < count; ++i) {
    float q[4];
    for (float& v : q) v = normal(rng);
    QuaternionToRotmat(q, r9 + 9 * i);
  }
}

float Norm3(const float* a) {
  return std::sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
}

TEST(KinematicsTest, MakeSkeletonComputesOffsets) {
  auto s = MakeSkeleton({1, 2, 3, 1, 3, 3, 0, 0, 0}, {-1, 0, 1});
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->num_joints(), 3);
  const std::vector<float> want = {1, 2, 3, 0, 1, 0, -1, -3, -3};
  EXPECT_EQ(s->offsets, want);
  EXPECT_EQ(s->parents, (std::vector<int>{-1, 0, 1}));
}

TEST(KinematicsTest, MakeSkeletonValidates) {
  using V = std::vector<float>;
  EXPECT_EQ(MakeSkeleton(V{}, {}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(MakeSkeleton(V(6, 0.0f), {-1, 0, 0}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(MakeSkeleton(V(6, 0.0f), {0, 0}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(MakeSkeleton(V(6, 0.0f), {-1, 1}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(MakeSkeleton(V(9, 0.0f), {-1, 2, 0}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(MakeSkeleton(V(6, 0.0f), {-1, -1}).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(MakeSkeleton(V{0, 0, NAN}, {-1}).status().code(),
            absl::StatusCode::kInvalidArgument);
  std::vector<int> chain(kMaxJoints + 1);
  for (int j = 0; j <= kMaxJoints; ++j) chain[j] = j - 1;
  EXPECT_EQ(MakeSkeleton(V(3 * (kMaxJoints + 1), 0.0f), chain).status().code(),
            absl::StatusCode::kInvalidArgument);
  chain.pop_back();
  EXPECT_TRUE(MakeSkeleton(V(3 * kMaxJoints, 0.0f), chain).ok());
}

TEST(KinematicsTest, IdentityRotationsGiveRestPose) {
  const Skeleton skeleton = TestSkeleton();
  std::vector<float> r(24 * 9, 0.0f);
  for (int j = 0; j < 24; ++j) r[9 * j] = r[9 * j + 4] = r[9 * j + 8] = 1.0f;
  std::vector<float> joints(72), global(24 * 9);
  ForwardKinematics(skeleton, r.data(), joints.data(), global.data());
  for (int i = 0; i < 72; ++i) {
    EXPECT_NEAR(joints[i], skeleton.rest_pose[i], 1e-6f) << i;
  }
  EXPECT_EQ(global, r);
  // The same from 6-D identities.
  std::vector<float> x6(24 * 6);
  for (int j = 0; j < 24; ++j) RotmatToRot6d(&r[9 * j], &x6[6 * j]);
  ForwardKinematicsRot6d(skeleton, x6.data(), joints.data());
  for (int i = 0; i < 72; ++i) {
    EXPECT_NEAR(joints[i], skeleton.rest_pose[i], 1e-6f) << i;
  }
}

TEST(KinematicsTest, KeepsBoneLengthsAndRoot) {
  const Skeleton skeleton = TestSkeleton();
  std::mt19937 rng(1);
  std::vector<float> r(24 * 9), joints(72), global(24 * 9);
  for (int n = 0; n < 100; ++n) {
    RandomRotmats(rng, 24, r.data());
    ForwardKinematics(skeleton, r.data(), joints.data(), global.data());
    for (int k = 0; k < 3; ++k) EXPECT_EQ(joints[k], skeleton.rest_pose[k]);
    for (int j = 1; j < 24; ++j) {
      const int p = skeleton.parents[j];
      const float d[3] = {joints[3 * j] - joints[3 * p],
                          joints[3 * j + 1] - joints[3 * p + 1],
                          joints[3 * j + 2] - joints[3 * p + 2]};
      EXPECT_NEAR(Norm3(d), Norm3(&skeleton.offsets[3 * j]), 2e-6f) << j;
      // The bone is the parent's global rotation applied to the offset.
      float want[3];
      MatVec3(&global[9 * p], &skeleton.offsets[3 * j], want);
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(d[k], want[k], 1e-6f);
      // Global rotation = parent's global times local.
      float g[9];
      MatMul3(&global[9 * p], &r[9 * j], g);
      for (int k = 0; k < 9; ++k) EXPECT_NEAR(global[9 * j + k], g[k], 1e-6f);
    }
  }
}

TEST(KinematicsTest, Rot6dMatchesRotmatPath) {
  const Skeleton skeleton = TestSkeleton();
  std::mt19937 rng(2);
  std::normal_distribution<float> normal;
  std::vector<float> x6(24 * 6), r(24 * 9), a(72), b(72);
  for (int n = 0; n < 50; ++n) {
    for (float& v : x6) v = normal(rng);
    Rot6dToRotmatBatch(x6.data(), 24, r.data());
    ForwardKinematics(skeleton, r.data(), a.data(), nullptr);
    ForwardKinematicsRot6d(skeleton, x6.data(), b.data());
    EXPECT_EQ(a, b);
  }
}

TEST(KinematicsTest, TorchMatchesRaw) {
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

TEST(KinematicsTest, TorchIsDifferentiable) {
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

TEST(KinematicsTest, TorchRejectsBadInput) {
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
TEST(KinematicsTest, MatchesPublishedReferenceJoints) {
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
