// ComposeTimeline on synthetic candidate clips (smooth joint rotations and a
// walking root, joints by forward kinematics), so motion/ is tested without
// the model; tests/model/timeline_generator_test.cc runs it on the model's
// own candidates.
#include "motion/timeline/timeline_compose.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "gtest/gtest.h"
#include "motion/kinematics.h"
#include "motion/rotation.h"
#include "motion/timeline/timeline_geometry.h"
#include "motion/timeline/timeline_plan.h"
#include "tests/common/test_skeleton.h"

namespace mugl {
namespace {

std::vector<int> PeoplePerClass() {
  std::vector<int> people(120, 1);
  for (int c : {52, 55, 58, 59}) people[c] = 2;
  return people;
}

Motion SyntheticClip(const Skeleton& skeleton, int class_id, int people,
                     uint64_t seed, int index) {
  const int J = skeleton.num_joints();
  Motion m;
  m.class_id = class_id;
  m.num_people = people;
  m.num_frames = 8 + static_cast<int>((seed + 5 * index) % 15);
  m.fps = 7.5f;
  const size_t bodies = static_cast<size_t>(m.num_frames) * people;
  m.rotations.resize(bodies * J * 4);
  m.trajectory.resize(bodies * 3);
  m.joints.resize(bodies * J * 3);
  const float phase = 0.37f * index + 0.11f * static_cast<float>(seed % 7);
  for (int t = 0; t < m.num_frames; ++t) {
    for (int p = 0; p < people; ++p) {
      const size_t slot = static_cast<size_t>(t) * people + p;
      float local[kMaxJoints * 9];
      for (int j = 0; j < J; ++j) {
        const float a = 0.25f * std::sin(0.4f * t + phase + 0.5f * j + p);
        const float v[3] = {a * 0.6f, j == 0 ? 0.3f * phase + 0.05f * t : a,
                            a * 0.3f};
        float* q = &m.rotations[(slot * J + j) * 4];
        QuatExp(v, q);
        QuaternionToRotmat(q, local + 9 * j);
      }
      float* tr = &m.trajectory[slot * 3];
      tr[0] = 0.03f * t + 0.1f * index + 0.8f * p;
      tr[1] = 0.01f * std::sin(0.5f * t);
      tr[2] = 2.8f + 0.01f * t * p;
      float* joints = &m.joints[slot * J * 3];
      ForwardKinematics(skeleton, local, joints, nullptr);
      for (int j = 0; j < J; ++j) {
        for (int k = 0; k < 3; ++k) joints[3 * j + k] += tr[k];
      }
    }
  }
  return m;
}

std::vector<std::vector<Motion>> Candidates(const Skeleton& skeleton,
                                            const TimelineSpec& spec) {
  const std::vector<int> people = PeoplePerClass();
  std::vector<std::vector<Motion>> out;
  for (const CandidateRequest& r : PlanTimelineCandidates(spec, people)) {
    std::vector<Motion> list;
    for (int i = 0; i < r.count; ++i) {
      list.push_back(
          SyntheticClip(skeleton, r.class_id, people[r.class_id], r.seed, i));
    }
    out.push_back(std::move(list));
  }
  return out;
}

TimelineSpec Spec() {
  TimelineSpec spec;
  spec.seed = 3;
  spec.segments = {{58, 3.0, 0}, {9, 5.0, 0}, {55, 0, 0}, {52, 0, 11}};
  return spec;
}

float Step(const Motion& m, int t, int p, int j, int J) {
  const float* a =
      &m.joints[((static_cast<size_t>(t) * m.num_people + p) * J + j) * 3];
  const float* b =
      &m.joints[((static_cast<size_t>(t - 1) * m.num_people + p) * J + j) * 3];
  return std::sqrt((a[0] - b[0]) * (a[0] - b[0]) +
                   (a[1] - b[1]) * (a[1] - b[1]) +
                   (a[2] - b[2]) * (a[2] - b[2]));
}

TEST(TimelineComposeTest, DeterministicAndCoveringEveryFrame) {
  const Skeleton skeleton = testing::TestSkeleton();
  const TimelineSpec spec = Spec();
  const auto candidates = Candidates(skeleton, spec);
  auto a = ComposeTimeline(spec, skeleton, PeoplePerClass(), candidates);
  auto b = ComposeTimeline(spec, skeleton, PeoplePerClass(), candidates);
  ASSERT_TRUE(a.ok()) << a.status();
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(a->motion.joints, b->motion.joints);
  EXPECT_EQ(a->motion.rotations, b->motion.rotations);
  EXPECT_EQ(a->motion.num_people, 2);
  ASSERT_EQ(a->segments.size(), 4u);
  EXPECT_EQ(a->segments[0].num_frames, 23);  // 3 s at 7.5 fps, rounded
  EXPECT_EQ(a->segments[1].num_frames, 38);  // 37.5 rounded
  EXPECT_EQ(a->segments[3].num_frames, 11);
  int next = 0;
  for (const TimelineSegmentRange& r : a->segments) {
    EXPECT_EQ(r.first_frame, next);
    next += r.num_frames;
  }
  EXPECT_EQ(next, a->motion.num_frames);
  EXPECT_EQ(a->motion.class_id, 58);
  EXPECT_EQ(a->motion.seed, 3u);
}

TEST(TimelineComposeTest, SeamsContinueRootAndKeepBones) {
  const Skeleton skeleton = testing::TestSkeleton();
  const int J = skeleton.num_joints();
  const TimelineSpec spec = Spec();
  const auto candidates = Candidates(skeleton, spec);
  auto t = ComposeTimeline(spec, skeleton, PeoplePerClass(), candidates);
  ASSERT_TRUE(t.ok()) << t.status();
  const Motion& m = t->motion;
  // At every segment seam person 1's root continues its last step.
  for (size_t s = 1; s < t->segments.size(); ++s) {
    const int f = t->segments[s].first_frame;
    for (int k = 0; k < 3; ++k) {
      const float p0 = m.joints[((f - 2) * 2 * J) * 3 + k];
      const float p1 = m.joints[((f - 1) * 2 * J) * 3 + k];
      const float p2 = m.joints[(f * 2 * J) * 3 + k];
      EXPECT_NEAR(p2, 2 * p1 - p0, 1e-4f) << "seam " << s << " axis " << k;
    }
  }
  // No step much larger than the candidates' largest: these clips are
  // arbitrary sinusoids with nothing to match, so a seam's blend may add a
  // half (the model's own clips keep within 2 cm: the model test).
  float inside = 0;
  for (const auto& list : candidates) {
    for (const Motion& c : list) {
      for (int f = 1; f < c.num_frames; ++f) {
        for (int p = 0; p < c.num_people; ++p) {
          for (int j = 0; j < J; ++j)
            inside = std::max(inside, Step(c, f, p, j, J));
        }
      }
    }
  }
  for (int f = 1; f < m.num_frames; ++f) {
    for (int p = 0; p < 2; ++p) {
      for (int j = 0; j < J; ++j) {
        ASSERT_LE(Step(m, f, p, j, J), 1.5f * inside + 0.02f)
            << "frame " << f << " person " << p << " joint " << j;
      }
    }
  }
  // Bones keep their rest lengths (joints by FK).
  for (int f = 0; f < m.num_frames; ++f) {
    for (int p = 0; p < 2; ++p) {
      const float* joints = &m.joints[(static_cast<size_t>(f) * 2 + p) * J * 3];
      for (int j = 1; j < J; ++j) {
        const int q = skeleton.parents[j];
        const float rest = testing::Norm3(std::vector<float>{
            skeleton.offsets[3 * j], skeleton.offsets[3 * j + 1],
            skeleton.offsets[3 * j + 2]}
                                              .data());
        const float d[3] = {joints[3 * j] - joints[3 * q],
                            joints[3 * j + 1] - joints[3 * q + 1],
                            joints[3 * j + 2] - joints[3 * q + 2]};
        ASSERT_NEAR(testing::Norm3(d), rest, 1e-5f + 1e-5f * rest);
      }
    }
  }
}

TEST(TimelineComposeTest, RefusesCandidatesThatDoNotMatchThePlan) {
  const Skeleton skeleton = testing::TestSkeleton();
  const TimelineSpec spec = Spec();
  auto candidates = Candidates(skeleton, spec);
  auto fewer = candidates;
  fewer.pop_back();
  EXPECT_EQ(
      ComposeTimeline(spec, skeleton, PeoplePerClass(), fewer).status().code(),
      absl::StatusCode::kInvalidArgument);
  auto short_list = candidates;
  short_list[1].pop_back();
  EXPECT_EQ(ComposeTimeline(spec, skeleton, PeoplePerClass(), short_list)
                .status()
                .code(),
            absl::StatusCode::kInvalidArgument);
  auto upsampled = candidates;
  upsampled[0][3].upsampled = true;
  EXPECT_EQ(ComposeTimeline(spec, skeleton, PeoplePerClass(), upsampled)
                .status()
                .code(),
            absl::StatusCode::kInvalidArgument);
  auto no_rotations = candidates;
  no_rotations[2][0].rotations.clear();
  EXPECT_EQ(ComposeTimeline(spec, skeleton, PeoplePerClass(), no_rotations)
                .status()
                .code(),
            absl::StatusCode::kInvalidArgument);
  TimelineSpec bad = spec;
  bad.segments[0].frames = -2;
  EXPECT_EQ(ComposeTimeline(bad, skeleton, PeoplePerClass(), candidates)
                .status()
                .message(),
            "segments[0]: duration -2 frames is not positive");
}

}  // namespace
}  // namespace mugl
