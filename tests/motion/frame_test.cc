#include "motion/frame.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "gtest/gtest.h"
#include "motion/kinematics.h"
#include "motion/motion.h"
#include "motion/rotation.h"

namespace mugl {
namespace {

// The real rest pose (skeleton.npy: a 128-byte header, then 24 x 3
// little-endian float64), or a synthetic one if the file is absent.
Skeleton TestSkeleton() {
  std::vector<float> rest(72);
  std::ifstream in(std::string(MUGL_SHARED_DIR) + "/skeleton.npy",
                   std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(in)),
                    std::istreambuf_iterator<char>());
  if (bytes.size() == 128 + 72 * 8) {
    for (int i = 0; i < 72; ++i) {
      double v;
      std::memcpy(&v, bytes.data() + 128 + 8 * i, 8);
      rest[i] = static_cast<float>(v);
    }
  } else {
    std::mt19937 rng(99);
    std::uniform_real_distribution<float> u(-0.5f, 0.5f);
    for (float& v : rest) v = u(rng);
  }
  return *MakeSkeleton(
      rest, std::vector<int>(kMuglParents, kMuglParents + kMuglNumJoints));
}

// joints[b] = FK(skeleton, rotations[b]) + trajectory[b] for every body b.
std::vector<float> JointsFromRotations(const Skeleton& skeleton,
                                       const std::vector<float>& rotations,
                                       const std::vector<float>& trajectory) {
  const int num_joints = skeleton.num_joints();
  const size_t bodies = trajectory.size() / 3;
  std::vector<float> joints(bodies * num_joints * 3);
  std::vector<float> local(num_joints * 9);
  for (size_t b = 0; b < bodies; ++b) {
    for (int j = 0; j < num_joints; ++j) {
      QuaternionToRotmat(&rotations[(b * num_joints + j) * 4], &local[9 * j]);
    }
    float* out = &joints[b * num_joints * 3];
    ForwardKinematics(skeleton, local.data(), out, nullptr);
    for (int j = 0; j < num_joints; ++j) {
      for (int k = 0; k < 3; ++k) out[3 * j + k] += trajectory[3 * b + k];
    }
  }
  return joints;
}

Motion RandomCameraMotion(const Skeleton& skeleton, int frames, int people,
                          uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal;
  Motion m;
  m.num_frames = frames;
  m.num_people = people;
  m.fps = 7.5f;
  m.frame = CoordinateFrame::kCamera;
  m.rotations.resize(size_t{4} * frames * people * skeleton.num_joints());
  for (size_t i = 0; i < m.rotations.size(); i += 4) {
    float q[4], r[9];
    for (float& v : q) v = normal(rng);
    QuaternionToRotmat(q, r);
    RotmatToQuaternion(r, &m.rotations[i]);
  }
  m.trajectory.resize(size_t{3} * frames * people);
  for (float& v : m.trajectory) v = normal(rng);
  m.joints = JointsFromRotations(skeleton, m.rotations, m.trajectory);
  return m;
}

TEST(FrameTest, PointHelpers) {
  float p[6] = {1, 2, 3, -4, 5, -6};
  FlipPositionsYUp(p, 2);
  const float flipped[6] = {1, -2, -3, -4, -5, 6};
  for (int i = 0; i < 6; ++i) EXPECT_EQ(p[i], flipped[i]);
  const float centre[3] = {0.5f, -1.0f, 2.0f};
  float q[6] = {1, 2, 3, -4, 5, -6};
  CameraToYUpPositions(q, 2, centre);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(q[i], flipped[i] - centre[i % 3]);
  YUpToCameraPositions(q, 2, centre);
  const float original[6] = {1, 2, 3, -4, 5, -6};
  for (int i = 0; i < 6; ++i) EXPECT_EQ(q[i], original[i]);
}

TEST(FrameTest, QuaternionAndMatrixConjugationAgree) {
  std::mt19937 rng(1);
  std::normal_distribution<float> normal;
  const float f[9] = {1, 0, 0, 0, -1, 0, 0, 0, -1};
  for (int n = 0; n < 100; ++n) {
    float q[4], r[9];
    for (float& v : q) v = normal(rng);
    QuaternionToRotmat(q, r);
    // F R F^T by explicit products.
    float fr[9], frf[9];
    MatMul3(f, r, fr);
    MatMul3(fr, f, frf);
    float r2[9];
    std::memcpy(r2, r, sizeof(r));
    ConjugateRotmatsYUp(r2, 1);
    for (int i = 0; i < 9; ++i) EXPECT_EQ(r2[i], frf[i]);
    ConjugateQuaternionsYUp(q, 1);
    float rq[9];
    QuaternionToRotmat(q, rq);
    for (int i = 0; i < 9; ++i) EXPECT_NEAR(rq[i], frf[i], 1e-6f);
  }
}

TEST(FrameTest, FlipSkeleton) {
  const Skeleton camera = TestSkeleton();
  const Skeleton yup = FlipSkeletonYUp(camera);
  EXPECT_EQ(yup.parents, camera.parents);
  for (int j = 0; j < camera.num_joints(); ++j) {
    const float s[3] = {1, -1, -1};
    for (int k = 0; k < 3; ++k) {
      EXPECT_EQ(yup.rest_pose[3 * j + k], s[k] * camera.rest_pose[3 * j + k]);
      EXPECT_EQ(yup.offsets[3 * j + k], s[k] * camera.offsets[3 * j + k]);
    }
  }
  // The flipped skeleton is what MakeSkeleton makes of the flipped rest pose.
  const Skeleton remade = *MakeSkeleton(yup.rest_pose, yup.parents);
  for (size_t i = 0; i < remade.offsets.size(); ++i) {
    EXPECT_NEAR(remade.offsets[i], yup.offsets[i], 1e-7f);
  }
}

TEST(FrameTest, ForwardKinematicsInYUpReproducesConvertedJoints) {
  const Skeleton camera = TestSkeleton();
  const Skeleton yup = FlipSkeletonYUp(camera);
  Motion m = RandomCameraMotion(camera, 6, 2, 2);
  const Motion before = m;
  ASSERT_TRUE(ConvertMotionFrame(&m, camera).ok());
  EXPECT_EQ(m.frame, CoordinateFrame::kYUpCentered);
  EXPECT_EQ(m.num_frames, before.num_frames);
  EXPECT_EQ(m.fps, before.fps);
  // Person 1's root in frame 0 is the origin.
  for (int k = 0; k < 3; ++k) EXPECT_EQ(m.joints[k], 0.0f);
  // Points: F p - c with c = F root.
  const float c[3] = {before.joints[0], -before.joints[1], -before.joints[2]};
  const float s[3] = {1, -1, -1};
  for (size_t i = 0; i < m.joints.size(); ++i) {
    EXPECT_FLOAT_EQ(m.joints[i], s[i % 3] * before.joints[i] - c[i % 3]);
  }
  for (size_t i = 0; i < m.trajectory.size(); ++i) {
    EXPECT_FLOAT_EQ(m.trajectory[i],
                    s[i % 3] * before.trajectory[i] - c[i % 3]);
  }
  // FK in y-up on the flipped skeleton + converted trajectory.
  const std::vector<float> fk =
      JointsFromRotations(yup, m.rotations, m.trajectory);
  ASSERT_EQ(fk.size(), m.joints.size());
  for (size_t i = 0; i < fk.size(); ++i) {
    EXPECT_NEAR(fk[i], m.joints[i], 1e-5f) << i;
  }
  // Converting again is a no-op.
  const Motion once = m;
  ASSERT_TRUE(ConvertMotionFrame(&m, camera).ok());
  EXPECT_EQ(m.joints, once.joints);
  EXPECT_EQ(m.rotations, once.rotations);
}

TEST(FrameTest, CentreFromTrajectoryWhenJointsAbsent) {
  const Skeleton camera = TestSkeleton();
  Motion with_joints = RandomCameraMotion(camera, 3, 1, 3);
  Motion without = with_joints;
  without.joints.clear();
  ASSERT_TRUE(ConvertMotionFrame(&with_joints, camera).ok());
  ASSERT_TRUE(ConvertMotionFrame(&without, camera).ok());
  EXPECT_TRUE(without.joints.empty());
  EXPECT_EQ(without.rotations, with_joints.rotations);
  for (size_t i = 0; i < without.trajectory.size(); ++i) {
    EXPECT_NEAR(without.trajectory[i], with_joints.trajectory[i], 1e-6f);
  }
}

TEST(FrameTest, RotationsOptionalAndSizesChecked) {
  const Skeleton camera = TestSkeleton();
  Motion m = RandomCameraMotion(camera, 4, 2, 4);
  m.rotations.clear();
  EXPECT_TRUE(ConvertMotionFrame(&m, camera).ok());

  Motion bad = RandomCameraMotion(camera, 4, 2, 5);
  bad.joints.pop_back();
  const Motion copy = bad;
  EXPECT_EQ(ConvertMotionFrame(&bad, camera).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(bad.frame, CoordinateFrame::kCamera);
  EXPECT_EQ(bad.joints, copy.joints);
  EXPECT_EQ(bad.trajectory, copy.trajectory);

  bad = RandomCameraMotion(camera, 4, 2, 6);
  bad.rotations.resize(bad.rotations.size() + 4);
  EXPECT_EQ(ConvertMotionFrame(&bad, camera).code(),
            absl::StatusCode::kInvalidArgument);
  bad = RandomCameraMotion(camera, 4, 2, 7);
  bad.num_people = 1;
  EXPECT_EQ(ConvertMotionFrame(&bad, camera).code(),
            absl::StatusCode::kInvalidArgument);

  Motion empty;
  EXPECT_TRUE(ConvertMotionFrame(&empty, camera).ok());
  EXPECT_EQ(empty.frame, CoordinateFrame::kYUpCentered);
}

}  // namespace
}  // namespace mugl
