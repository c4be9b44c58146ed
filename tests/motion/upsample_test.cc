#include "motion/upsample.h"

#include <algorithm>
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

constexpr int kJ = kMuglNumJoints;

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

// A smooth-ish random motion in the camera frame, with joints computed from
// its rotations and trajectory the way the generator does (6-D -> matrix ->
// FK; quaternions from the matrices, w >= 0).
Motion RandomMotion(const Skeleton& skeleton, int frames, int people,
                    uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal;
  Motion m;
  m.num_frames = frames;
  m.num_people = people;
  m.fps = 7.5f;
  const size_t bodies = size_t{1} * frames * people;
  m.rotations.resize(bodies * kJ * 4);
  m.trajectory.resize(bodies * 3);
  m.joints.resize(bodies * kJ * 3);
  std::vector<float> base(size_t{6} * people * kJ);
  for (float& v : base) v = normal(rng);
  for (int f = 0; f < frames; ++f) {
    for (int p = 0; p < people; ++p) {
      const size_t b = size_t{1} * f * people + p;
      float x6[kJ * 6], r[kJ * 9];
      for (int i = 0; i < kJ * 6; ++i) {
        x6[i] = base[p * kJ * 6 + i] + 0.3f * normal(rng);
      }
      Rot6dToRotmatBatch(x6, kJ, r);
      for (int j = 0; j < kJ; ++j) {
        RotmatToQuaternion(r + 9 * j, &m.rotations[(b * kJ + j) * 4]);
      }
      for (int k = 0; k < 3; ++k) {
        m.trajectory[3 * b + k] = 0.1f * f * (k + 1) + 0.05f * normal(rng);
      }
      float* joints = &m.joints[b * kJ * 3];
      ForwardKinematicsRot6d(skeleton, x6, joints);
      for (int j = 0; j < kJ; ++j) {
        for (int k = 0; k < 3; ++k)
          joints[3 * j + k] += m.trajectory[3 * b + k];
      }
    }
  }
  return m;
}

float Dot4(const float* a, const float* b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
}

TEST(UpsampleTest, FrameCountFpsAndNativeFrames) {
  const Skeleton skeleton = TestSkeleton();
  for (int people : {1, 2}) {
    const Motion before = RandomMotion(skeleton, 9, people, 1 + people);
    Motion m = before;
    ASSERT_TRUE(UpsampleMotion(skeleton, 4, &m).ok());
    EXPECT_EQ(m.num_frames, 8 * 4 + 1);
    EXPECT_EQ(m.fps, 30.0f);
    EXPECT_EQ(m.num_people, people);
    EXPECT_EQ(m.frame, CoordinateFrame::kCamera);
    ASSERT_EQ(m.joints.size(), size_t{33} * people * kJ * 3);
    ASSERT_EQ(m.trajectory.size(), size_t{33} * people * 3);
    ASSERT_EQ(m.rotations.size(), size_t{33} * people * kJ * 4);
    const size_t jf = size_t{1} * people * kJ * 3;  // joint floats per frame
    const size_t tf = size_t{1} * people * 3;
    const size_t qf = size_t{1} * people * kJ * 4;
    for (int k = 0; k < 9; ++k) {
      const size_t f = 4 * k;
      for (size_t i = 0; i < jf; ++i) {
        EXPECT_EQ(m.joints[f * jf + i], before.joints[k * jf + i]);
      }
      for (size_t i = 0; i < tf; ++i) {
        EXPECT_EQ(m.trajectory[f * tf + i], before.trajectory[k * tf + i]);
      }
      for (size_t i = 0; i < qf; i += 4) {
        // The same quaternion, up to the sign chosen for continuity.
        const float* got = &m.rotations[f * qf + i];
        const float* want = &before.rotations[k * qf + i];
        const float sign = Dot4(got, want) < 0 ? -1.0f : 1.0f;
        for (int c = 0; c < 4; ++c) EXPECT_EQ(got[c], sign * want[c]);
      }
    }
  }
}

TEST(UpsampleTest, BoneLengthsExactInEveryFrame) {
  const Skeleton skeleton = TestSkeleton();
  Motion m = RandomMotion(skeleton, 12, 2, 5);
  ASSERT_TRUE(UpsampleMotion(skeleton, 4, &m).ok());
  float worst = 0.0f;
  for (int b = 0; b < m.num_frames * m.num_people; ++b) {
    const float* joints = &m.joints[size_t{1} * b * kJ * 3];
    // The root sits at J_0 + translation.
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(joints[k], skeleton.rest_pose[k] + m.trajectory[3 * b + k],
                  1e-6f);
    }
    for (int j = 1; j < kJ; ++j) {
      const int p = skeleton.parents[j];
      float d2 = 0.0f, o2 = 0.0f;
      for (int k = 0; k < 3; ++k) {
        const float d = joints[3 * j + k] - joints[3 * p + k];
        d2 += d * d;
        o2 += skeleton.offsets[3 * j + k] * skeleton.offsets[3 * j + k];
      }
      worst = std::max(worst, std::fabs(std::sqrt(d2) - std::sqrt(o2)));
    }
  }
  EXPECT_LT(worst, 5e-6f);
}

TEST(UpsampleTest, InBetweenFramesInterpolate) {
  const Skeleton skeleton = TestSkeleton();
  const Motion before = RandomMotion(skeleton, 6, 1, 7);
  Motion m = before;
  ASSERT_TRUE(UpsampleMotion(skeleton, 4, &m).ok());
  const size_t qf = size_t{kJ} * 4;
  // Rotations: slerp between the native neighbours (sign-continuous).
  for (int f = 0; f < m.num_frames - 1; ++f) {
    const int k = f / 4, s = f % 4;
    if (s == 0) continue;
    for (int j = 0; j < kJ; ++j) {
      const float* a = &m.rotations[4 * k * qf + 4 * j];
      const float* b = &m.rotations[4 * (k + 1) * qf + 4 * j];
      float want[4];
      Slerp(a, b, s / 4.0f, want);
      const float* got = &m.rotations[f * qf + 4 * j];
      for (int c = 0; c < 4; ++c) EXPECT_NEAR(got[c], want[c], 1e-6f);
      EXPECT_GE(Dot4(got, a), 0.0f);
    }
  }
  // Trajectory: at t = 1/2, uniform Catmull-Rom is (-p0 + 9 p1 + 9 p2 - p3) /
  // 16, with the end points duplicated.
  for (int k = 0; k + 1 < before.num_frames; ++k) {
    const int k0 = std::max(k - 1, 0);
    const int k3 = std::min(k + 2, before.num_frames - 1);
    for (int c = 0; c < 3; ++c) {
      const float want =
          (-before.trajectory[3 * k0 + c] + 9 * before.trajectory[3 * k + c] +
           9 * before.trajectory[3 * (k + 1) + c] -
           before.trajectory[3 * k3 + c]) /
          16;
      EXPECT_NEAR(m.trajectory[3 * (4 * k + 2) + c], want, 1e-5f) << k;
    }
  }
  // Catmull-Rom, which for interior segments of evenly spaced
  // collinear points is linear.
  Motion line = before;
  for (int f = 0; f < line.num_frames; ++f) {
    for (int k = 0; k < 3; ++k) line.trajectory[3 * f + k] = 0.5f * f - k;
  }
  line.joints.clear();
  ASSERT_TRUE(UpsampleMotion(skeleton, 4, &line).ok());
  for (int f = 4; f <= 4 * (before.num_frames - 2); ++f) {
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(line.trajectory[3 * f + k], 0.125f * f - k, 1e-6f) << f;
    }
  }
  // Joints were empty: they are now computed for every frame, native ones
  // included (close to the generator's, which came from 6-D).
  ASSERT_EQ(line.joints.size(), size_t{21} * kJ * 3);
}

TEST(UpsampleTest, SignFlippedInputStaysOnShortArc) {
  const Skeleton skeleton = TestSkeleton();
  Motion m = RandomMotion(skeleton, 4, 1, 8);
  // Negate every quaternion of native frame 2: the same rotations.
  const size_t qf = size_t{kJ} * 4;
  const Motion reference = m;
  for (size_t i = 2 * qf; i < 3 * qf; ++i) m.rotations[i] = -m.rotations[i];
  Motion ref = reference;
  ASSERT_TRUE(UpsampleMotion(skeleton, 4, &m).ok());
  ASSERT_TRUE(UpsampleMotion(skeleton, 4, &ref).ok());
  for (size_t i = 0; i < m.joints.size(); ++i) {
    EXPECT_NEAR(m.joints[i], ref.joints[i], 1e-6f);
  }
  for (int f = 1; f < m.num_frames; ++f) {
    for (int j = 0; j < kJ; ++j) {
      EXPECT_GE(Dot4(&m.rotations[f * qf + 4 * j],
                     &m.rotations[(f - 1) * qf + 4 * j]),
                0.0f);
    }
  }
}

TEST(UpsampleTest, SingleFrameAndFactorOne) {
  const Skeleton skeleton = TestSkeleton();
  Motion one = RandomMotion(skeleton, 1, 2, 9);
  const Motion before = one;
  ASSERT_TRUE(UpsampleMotion(skeleton, 4, &one).ok());
  EXPECT_EQ(one.num_frames, 1);
  EXPECT_EQ(one.fps, 30.0f);
  EXPECT_EQ(one.joints, before.joints);
  EXPECT_EQ(one.rotations, before.rotations);
  EXPECT_EQ(one.trajectory, before.trajectory);

  Motion same = RandomMotion(skeleton, 5, 1, 10);
  const Motion same_before = same;
  ASSERT_TRUE(UpsampleMotion(skeleton, 1, &same).ok());
  EXPECT_EQ(same.num_frames, 5);
  EXPECT_EQ(same.joints, same_before.joints);

  Motion empty;
  empty.fps = 7.5f;
  ASSERT_TRUE(UpsampleMotion(skeleton, 4, &empty).ok());
  EXPECT_EQ(empty.num_frames, 0);
}

TEST(UpsampleTest, RejectsBadInput) {
  const Skeleton skeleton = TestSkeleton();
  const Motion good = RandomMotion(skeleton, 3, 2, 11);
  Motion m = good;
  m.rotations.clear();
  EXPECT_EQ(UpsampleMotion(skeleton, 4, &m).code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(m.num_frames, 3);
  EXPECT_EQ(m.fps, good.fps);
  m = good;
  m.trajectory.pop_back();
  EXPECT_EQ(UpsampleMotion(skeleton, 4, &m).code(),
            absl::StatusCode::kInvalidArgument);
  m = good;
  m.joints.pop_back();
  EXPECT_EQ(UpsampleMotion(skeleton, 4, &m).code(),
            absl::StatusCode::kInvalidArgument);
  m = good;
  EXPECT_EQ(UpsampleMotion(skeleton, 0, &m).code(),
            absl::StatusCode::kInvalidArgument);
  m = good;
  m.frame = CoordinateFrame::kYUpCentered;
  EXPECT_EQ(UpsampleMotion(skeleton, 4, &m).code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(m.joints, good.joints);
}

}  // namespace
}  // namespace mugl
