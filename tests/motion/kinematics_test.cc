#include "motion/kinematics.h"

#include <cmath>
#include <cstdint>
#include <vector>

#include "absl/status/status.h"
#include "gtest/gtest.h"
#include "motion/rotation.h"
#include "tests/common/test_skeleton.h"

namespace mugl {
namespace {

using ::mugl::testing::MuglParents;
using ::mugl::testing::Norm3;
using ::mugl::testing::RandomRotmats;
using ::mugl::testing::TestSkeleton;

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

}  // namespace
}  // namespace mugl
