#include "motion/timeline/timeline_plan.h"

#include <set>
#include <vector>

#include "gtest/gtest.h"

namespace mugl {
namespace {

// The published table's person counts: 26 two-person classes.
std::vector<int> PeoplePerClass() {
  std::vector<int> people(120, 1);
  for (int c : {19, 49, 50, 51, 52, 53, 54, 55, 57, 58, 59}) people[c] = 2;
  for (int c = 105; c < 120; ++c) people[c] = 2;
  return people;
}

TEST(TimelinePlanTest, OneRequestPerSegmentPlusIdleClipsForPersonTwo) {
  TimelineSpec spec;
  spec.seed = 9;
  spec.segments = {{58, 4.0, 0}, {9, 6.0, 0}, {55, 0, 0}};
  const std::vector<CandidateRequest> plan =
      PlanTimelineCandidates(spec, PeoplePerClass());
  ASSERT_EQ(plan.size(), 4u);
  EXPECT_EQ(plan[0].segment, 0);
  EXPECT_EQ(plan[0].class_id, 58);
  EXPECT_FALSE(plan[0].idle_partner);
  EXPECT_EQ(plan[1].segment, 1);
  EXPECT_EQ(plan[1].class_id, 9);
  EXPECT_EQ(plan[2].segment, 1);
  EXPECT_EQ(plan[2].class_id, kTimelineIdleClass);
  EXPECT_TRUE(plan[2].idle_partner);
  EXPECT_EQ(plan[3].class_id, 55);
  // 4 s = 30 native frames: two clips of 16; 45 frames: three.
  EXPECT_EQ(plan[0].count,
            kTimelineBaseCandidates + kTimelineCandidatesPerChainedClip);
  EXPECT_EQ(plan[1].count,
            kTimelineBaseCandidates + 2 * kTimelineCandidatesPerChainedClip);
  EXPECT_EQ(plan[3].count, kTimelineBaseCandidates);
  int64_t total = 0;
  std::set<uint64_t> seeds;
  for (const CandidateRequest& r : plan) {
    total += r.count;
    seeds.insert(r.seed);
  }
  EXPECT_EQ(TimelineMotionCost(plan), total);
  EXPECT_EQ(seeds.size(), plan.size());
}

TEST(TimelinePlanTest, SeedsAreAFunctionOfSeedAndPosition) {
  EXPECT_EQ(TimelineCandidateSeed(5, 2, false),
            TimelineCandidateSeed(5, 2, false));
  EXPECT_NE(TimelineCandidateSeed(5, 2, false),
            TimelineCandidateSeed(5, 2, true));
  EXPECT_NE(TimelineCandidateSeed(5, 2, false),
            TimelineCandidateSeed(5, 3, false));
  EXPECT_NE(TimelineCandidateSeed(5, 2, false),
            TimelineCandidateSeed(6, 2, false));
  TimelineSpec spec;
  spec.seed = 5;
  spec.segments = {{9, 2.0, 0}, {9, 2.0, 0}};
  const auto plan = PlanTimelineCandidates(spec, PeoplePerClass());
  ASSERT_EQ(plan.size(), 2u);  // one person: no idle clips
  EXPECT_EQ(plan[1].seed, TimelineCandidateSeed(5, 1, false));
  EXPECT_NE(plan[0].seed, plan[1].seed);
}

TEST(TimelinePlanTest, CountsAreCapped) {
  TimelineSpec spec;
  spec.segments = {{9, 120.0, 0}};
  const auto plan = PlanTimelineCandidates(spec, PeoplePerClass());
  EXPECT_EQ(plan[0].count, kTimelineMaxCandidates);
}

TEST(TimelinePlanTest, IdleClassFallsBackToAOnePersonClass) {
  std::vector<int> people(120, 2);
  people[7] = 1;
  EXPECT_EQ(TimelineIdleClass(people), 7);
  EXPECT_EQ(TimelineIdleClass(PeoplePerClass()), kTimelineIdleClass);
  EXPECT_EQ(TimelineIdleClass(std::vector<int>(3, 2)), -1);
}

TEST(TimelinePlanTest, CandidatesAreNativeCameraWithRotations) {
  const OutputOptions o = TimelineCandidateOptions();
  EXPECT_FALSE(o.upsample);
  EXPECT_EQ(o.frame, CoordinateFrame::kCamera);
  EXPECT_TRUE(o.include_rotations);
}

}  // namespace
}  // namespace mugl
