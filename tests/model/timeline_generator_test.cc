// Timelines end to end (issue 24): plan, generation and composition on the
// random test checkpoint, and on the published weights when
// ../shared/mugl-official is present.
#include "model/timeline_generator.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "model/generator.h"
#include "motion/kinematics.h"
#include "motion/motion.h"
#include "motion/timeline/timeline_plan.h"
#include "motion/timeline/timeline_spec.h"
#include "tests/common/shared_data.h"
#include "tests/motion/export/test_motions.h"

namespace mugl {
namespace {

// Two-person classes of the published table (and the synthetic one):
// walking towards, shaking hands, hugging, walking apart.
constexpr int kWalkingTowards = 58;
constexpr int kShakingHands = 55;
constexpr int kHugging = 52;
constexpr int kWalkingApart = 59;

TimelineSpec MixedSpec(uint64_t seed) {
  TimelineSpec spec;
  spec.seed = seed;
  spec.segments = {
      {kWalkingTowards, 4.0, 0}, {kShakingHands, 3.0, 0}, {9, 5.0, 0},
      {kHugging, 0, 0},          {kWalkingApart, 6.5, 0}, {25, 2.0, 0}};
  return spec;
}

float Distance(const float* a, const float* b) {
  const float dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

// The largest per-frame step of any joint of any person (and where).
float MaxJointStep(const Motion& m, int num_joints, bool root_only,
                   std::string* where = nullptr) {
  float best = 0;
  const int stride = m.num_people * num_joints * 3;
  for (int t = 1; t < m.num_frames; ++t) {
    for (int p = 0; p < m.num_people; ++p) {
      for (int j = 0; j < (root_only ? 1 : num_joints); ++j) {
        const size_t at = static_cast<size_t>(p * num_joints + j) * 3;
        const float step = Distance(&m.joints[t * stride + at],
                                    &m.joints[(t - 1) * stride + at]);
        if (step > best) {
          best = step;
          if (where != nullptr) {
            *where = absl::StrCat("frame ", t, " person ", p, " joint ", j);
          }
        }
      }
    }
  }
  return best;
}

void ExpectBonesKept(const Motion& m, const Skeleton& skeleton) {
  const int J = skeleton.num_joints();
  for (int t = 0; t < m.num_frames; ++t) {
    for (int p = 0; p < m.num_people; ++p) {
      const float* joints =
          &m.joints[(static_cast<size_t>(t) * m.num_people + p) * J * 3];
      for (int j = 1; j < J; ++j) {
        const int parent = skeleton.parents[j];
        const float rest = Distance(&skeleton.rest_pose[3 * j],
                                    &skeleton.rest_pose[3 * parent]);
        ASSERT_NEAR(Distance(joints + 3 * j, joints + 3 * parent), rest,
                    2e-5f + 2e-5f * rest)
            << "frame " << t << " person " << p << " joint " << j;
      }
    }
  }
}

void ExpectRangesCover(const Timeline& timeline, const TimelineSpec& spec) {
  ASSERT_EQ(timeline.segments.size(), spec.segments.size());
  int next = 0;
  for (size_t s = 0; s < spec.segments.size(); ++s) {
    const TimelineSegmentRange& r = timeline.segments[s];
    EXPECT_EQ(r.class_id, spec.segments[s].class_id);
    EXPECT_EQ(r.first_frame, next) << "segment " << s;
    EXPECT_GE(r.num_frames, 1);
    const int asked = SegmentOutputFrames(spec.segments[s], spec.options);
    if (asked > 0) {
      EXPECT_EQ(r.num_frames, asked) << "segment " << s;
      if (spec.segments[s].seconds > 0) {
        EXPECT_LE(std::abs(r.num_frames - spec.segments[s].seconds *
                                              TimelineOutputFps(spec.options)),
                  1.0)
            << "segment " << s;
      }
    }
    next += r.num_frames;
  }
  EXPECT_EQ(next, timeline.motion.num_frames);
}

void CheckTimeline(const Generator& generator, const TimelineSpec& spec) {
  absl::StatusOr<Timeline> timeline = GenerateTimeline(generator, spec);
  ASSERT_TRUE(timeline.ok()) << timeline.status();
  const Motion& m = timeline->motion;
  const int J = generator.skeleton().num_joints();
  ExpectRangesCover(*timeline, spec);
  EXPECT_EQ(m.num_people, 2);
  EXPECT_EQ(m.seed, spec.seed);
  EXPECT_EQ(m.class_id, spec.segments[0].class_id);
  ASSERT_EQ(m.joints.size(),
            static_cast<size_t>(m.num_frames) * m.num_people * J * 3);
  ASSERT_EQ(m.rotations.size(),
            static_cast<size_t>(m.num_frames) * m.num_people * J * 4);
  ExpectBonesKept(m, generator.skeleton());

  // Continuity: no step of the composed motion (seams included) is larger
  // than the largest inside the candidates it came from, plus 10 % and 2 cm
  // (the blend carries the previous velocity into the next clip for a
  // window, so a seam between a fast end and a fast start in another
  // direction may pass either a little).
  const std::vector<CandidateRequest> plan =
      PlanTimelineCandidates(spec, generator.manifest().class_num_people);
  absl::StatusOr<std::vector<std::vector<Motion>>> candidates =
      GenerateTimelineCandidates(generator, plan, spec.viewpoint);
  ASSERT_TRUE(candidates.ok());
  float inside_root = 0, inside_joint = 0;
  for (const std::vector<Motion>& list : *candidates) {
    for (const Motion& c : list) {
      inside_root = std::max(inside_root, MaxJointStep(c, J, true));
      inside_joint = std::max(inside_joint, MaxJointStep(c, J, false));
    }
  }
  std::string where;
  EXPECT_LE(MaxJointStep(m, J, true, &where), 1.1f * inside_root + 0.02f)
      << where;
  EXPECT_LE(MaxJointStep(m, J, false, &where), 1.1f * inside_joint + 0.02f)
      << where;
}

TEST(TimelineGeneratorTest, SameRequestSameBytes) {
  const Generator& generator = testing::RandomGenerator();
  const TimelineSpec spec = MixedSpec(7);
  absl::StatusOr<Timeline> a = GenerateTimeline(generator, spec);
  absl::StatusOr<Timeline> b = GenerateTimeline(generator, spec);
  ASSERT_TRUE(a.ok() && b.ok()) << a.status() << b.status();
  ASSERT_EQ(a->motion.joints.size(), b->motion.joints.size());
  EXPECT_EQ(0, std::memcmp(a->motion.joints.data(), b->motion.joints.data(),
                           a->motion.joints.size() * sizeof(float)));
  EXPECT_EQ(a->motion.rotations, b->motion.rotations);
  EXPECT_EQ(a->motion.trajectory, b->motion.trajectory);
  ASSERT_EQ(a->segments.size(), b->segments.size());
  for (size_t s = 0; s < a->segments.size(); ++s) {
    EXPECT_EQ(a->segments[s].first_frame, b->segments[s].first_frame);
    EXPECT_EQ(a->segments[s].num_frames, b->segments[s].num_frames);
  }
  // Another seed, another timeline.
  absl::StatusOr<Timeline> c = GenerateTimeline(generator, MixedSpec(8));
  ASSERT_TRUE(c.ok());
  EXPECT_NE(a->motion.joints, c->motion.joints);
}

TEST(TimelineGeneratorTest, RandomCheckpointNative) {
  CheckTimeline(testing::RandomGenerator(), MixedSpec(3));
}

TEST(TimelineGeneratorTest, OnePersonTimelineHasOnePerson) {
  TimelineSpec spec;
  spec.seed = 5;
  spec.segments = {{9, 3.0, 0}, {25, 12.0, 0}, {0, 0, 0}};
  absl::StatusOr<Timeline> t =
      GenerateTimeline(testing::RandomGenerator(), spec);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_EQ(t->motion.num_people, 1);
  ExpectRangesCover(*t, spec);
  ExpectBonesKept(t->motion, testing::RandomGenerator().skeleton());
}

TEST(TimelineGeneratorTest, UpsampledYUpWithoutRotations) {
  TimelineSpec spec = MixedSpec(11);
  spec.options.upsample = true;
  spec.options.frame = CoordinateFrame::kYUpCentered;
  spec.options.include_rotations = false;
  spec.segments[2].seconds = 0;
  spec.segments[2].frames = 37;  // output frames at 30 fps
  absl::StatusOr<Timeline> t =
      GenerateTimeline(testing::RandomGenerator(), spec);
  ASSERT_TRUE(t.ok()) << t.status();
  const Motion& m = t->motion;
  EXPECT_TRUE(m.upsampled);
  EXPECT_FLOAT_EQ(m.fps, 30.0f);
  EXPECT_EQ(m.frame, CoordinateFrame::kYUpCentered);
  EXPECT_TRUE(m.rotations.empty());
  EXPECT_EQ(t->segments[2].num_frames, 37);
  ExpectRangesCover(*t, spec);
  // Person 1's root starts at the origin of the y-up frame.
  EXPECT_NEAR(m.joints[0], 0.0f, 1e-5f);
  EXPECT_NEAR(m.joints[1], 0.0f, 1e-5f);
  EXPECT_NEAR(m.joints[2], 0.0f, 1e-5f);
}

TEST(TimelineGeneratorTest, UpsampledFramesAreTrimmedToTheRequest) {
  TimelineSpec spec;
  spec.seed = 21;
  // 8 and 12 output frames at 30 fps: 6 native frames, upsampled to 21,
  // trimmed to 20.
  spec.segments = {{kShakingHands, 0, 8}, {9, 0, 12}};
  spec.options.upsample = true;
  absl::StatusOr<Timeline> t =
      GenerateTimeline(testing::RandomGenerator(), spec);
  ASSERT_TRUE(t.ok()) << t.status();
  EXPECT_EQ(t->motion.num_frames, 20);
  EXPECT_EQ(t->segments[1].first_frame, 8);
}

TEST(TimelineGeneratorTest, ValidationErrors) {
  const Generator& generator = testing::RandomGenerator();
  TimelineSpec spec = MixedSpec(1);
  spec.segments[2].seconds = -1;
  absl::StatusOr<Timeline> t = GenerateTimeline(generator, spec);
  ASSERT_FALSE(t.ok());
  EXPECT_EQ(t.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(t.status().message(), "segments[2]: duration -1 s is not positive");
  spec = MixedSpec(1);
  spec.segments[1].class_id = 500;
  t = GenerateTimeline(generator, spec);
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.status().message().find("segments[1]: unknown class id 500"),
            std::string::npos)
      << t.status();
  spec = MixedSpec(1);
  spec.viewpoint = 99;
  t = GenerateTimeline(generator, spec);
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.status().message().find("viewpoint"), std::string::npos);
}

// Person 2 during the one-person segments of a two-person timeline: present
// (finite), apart from person 1 (the model's own person 2 of a one-person
// class sits on person 1), moving (idle clips, not a frozen pose), and, with
// `same_floor`, standing on person 1's floor.
void ExpectPlausiblePartner(const Generator& generator,
                            const TimelineSpec& spec, bool same_floor) {
  absl::StatusOr<Timeline> t = GenerateTimeline(generator, spec);
  ASSERT_TRUE(t.ok()) << t.status();
  const Motion& m = t->motion;
  ASSERT_EQ(m.num_people, 2);
  const int J = generator.skeleton().num_joints();
  auto joint = [&](int f, int p, int j) {
    return &m.joints[((static_cast<size_t>(f) * 2 + p) * J + j) * 3];
  };
  for (float v : m.joints) ASSERT_TRUE(std::isfinite(v));
  const std::vector<int>& people = generator.manifest().class_num_people;
  for (size_t s = 0; s < spec.segments.size(); ++s) {
    if (people[spec.segments[s].class_id] != 1) continue;
    const TimelineSegmentRange& r = t->segments[s];
    float moved = 0, floor_gap = 0;
    for (int f = r.first_frame; f < r.first_frame + r.num_frames; ++f) {
      const float* a = joint(f, 0, 0);
      const float* b = joint(f, 1, 0);
      EXPECT_GT(std::hypot(a[0] - b[0], a[2] - b[2]), 0.3f)
          << "segment " << s << " frame " << f;
      for (int j = 0; j < J; ++j) {
        moved = std::max(moved,
                         Distance(joint(f, 1, j), joint(r.first_frame, 1, j)));
      }
      // Camera frame: y down, the lower foot has the larger y.
      const float foot1 = std::max(joint(f, 0, 10)[1], joint(f, 0, 11)[1]);
      const float foot2 = std::max(joint(f, 1, 10)[1], joint(f, 1, 11)[1]);
      floor_gap += std::fabs(foot1 - foot2) / r.num_frames;
    }
    EXPECT_GT(moved, 0.01f) << "segment " << s << ": person 2 frozen";
    if (same_floor) {
      EXPECT_LT(floor_gap, 0.1f) << "segment " << s;
    }
  }
}

TEST(TimelineGeneratorTest, PersonTwoIdlesThroughOnePersonSegments) {
  TimelineSpec spec;
  spec.seed = 13;
  spec.segments = {{9, 4.0, 0}, {kShakingHands, 3.0, 0}, {25, 5.0, 0}};
  ExpectPlausiblePartner(testing::RandomGenerator(), spec, false);
}

TEST(TimelineGeneratorTest, PublishedWeights) {
  MUGL_SKIP_WITHOUT_SHARED(testing::kPublishedWeightsFile);
  const Generator* generator = testing::PublishedGenerator();
  ASSERT_NE(generator, nullptr);
  for (uint64_t seed : {1, 2, 3}) CheckTimeline(*generator, MixedSpec(seed));
  TimelineSpec partner;
  partner.seed = 13;
  partner.segments = {{9, 4.0, 0}, {kShakingHands, 3.0, 0}, {25, 5.0, 0}};
  ExpectPlausiblePartner(*generator, partner, true);
  ExpectPlausiblePartner(*generator, MixedSpec(4), true);
  // The benchmark's 60-second, 10-segment timeline, upsampled.
  TimelineSpec spec;
  spec.seed = 42;
  spec.options.upsample = true;
  for (int c : {kWalkingTowards, kShakingHands, 9, kHugging, 25, 119, 36,
                kWalkingApart, 111, 35}) {
    spec.segments.push_back({c, 6.0, 0});
  }
  absl::StatusOr<Timeline> t = GenerateTimeline(*generator, spec);
  ASSERT_TRUE(t.ok()) << t.status();
  ExpectRangesCover(*t, spec);
  EXPECT_EQ(t->motion.num_frames, 1800);
  ExpectBonesKept(t->motion, generator->skeleton());
}

}  // namespace
}  // namespace mugl
