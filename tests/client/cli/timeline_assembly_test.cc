// The client's checks of a GenerateTimeline stream: parts put back together
// into one motion, and every way a stream can be broken refused.
#include "client/cli/timeline_assembly.h"

#include <vector>

#include "gtest/gtest.h"

namespace mugl::client {
namespace {

constexpr int kJoints = 2;

// Part of a two-person timeline of `total` frames: frames [first, first +
// count), each value its frame number; the head carries two segments.
v1::TimelinePart Part(int first, int count, int total) {
  v1::TimelinePart part;
  part.set_first_frame(first);
  part.set_total_frames(total);
  if (first == 0) {
    v1::TimelineSegmentRange* a = part.add_segments();
    a->set_class_id(3);
    a->set_first_frame(0);
    a->set_num_frames(total / 2);
    v1::TimelineSegmentRange* b = part.add_segments();
    b->set_class_id(55);
    b->set_first_frame(total / 2);
    b->set_num_frames(total - total / 2);
  }
  v1::Motion* m = part.mutable_motion();
  m->set_class_id(3);
  m->set_num_people(2);
  m->set_num_frames(count);
  m->set_num_joints(kJoints);
  m->set_fps(30);
  m->set_seed(7);
  m->set_upsampled(true);
  m->set_model_version("v1");
  for (int f = first; f < first + count; ++f) {
    for (int i = 0; i < 2 * kJoints * 3; ++i) m->add_joints(f);
    for (int i = 0; i < 2 * 3; ++i) m->add_trajectory(f);
    for (int i = 0; i < 2 * kJoints * 4; ++i) m->add_rotations(f);
  }
  return part;
}

absl::StatusOr<AssembledTimeline> Assemble(
    const std::vector<v1::TimelinePart>& parts) {
  TimelineAssembler assembler;
  for (const v1::TimelinePart& part : parts) {
    if (absl::Status added = assembler.Add(part); !added.ok()) return added;
  }
  return std::move(assembler).Finish();
}

TEST(TimelineAssemblyTest, PartsMakeOneMotion) {
  absl::StatusOr<AssembledTimeline> whole =
      Assemble({Part(0, 4, 10), Part(4, 4, 10), Part(8, 2, 10)});
  ASSERT_TRUE(whole.ok()) << whole.status();
  const Motion& m = whole->motion;
  EXPECT_EQ(m.num_frames, 10);
  EXPECT_EQ(m.num_people, 2);
  EXPECT_EQ(m.seed, 7u);
  ASSERT_EQ(m.joints.size(), 10u * 2 * kJoints * 3);
  ASSERT_EQ(m.rotations.size(), 10u * 2 * kJoints * 4);
  ASSERT_EQ(m.trajectory.size(), 10u * 2 * 3);
  for (int f = 0; f < 10; ++f) {
    EXPECT_EQ(m.joints[f * 2 * kJoints * 3], f);
    EXPECT_EQ(m.trajectory[f * 6 + 5], f);
  }
  ASSERT_EQ(whole->segments.size(), 2u);
  EXPECT_EQ(whole->segments[1].class_id, 55);
  EXPECT_EQ(whole->segments[1].first_frame, 5);
  EXPECT_EQ(whole->segments[1].num_frames, 5);
  EXPECT_EQ(whole->stamp.model_version, "v1");
}

TEST(TimelineAssemblyTest, OnePartIsTheWhole) {
  absl::StatusOr<AssembledTimeline> whole = Assemble({Part(0, 6, 6)});
  ASSERT_TRUE(whole.ok()) << whole.status();
  EXPECT_EQ(whole->motion.num_frames, 6);
}

void ExpectDataLoss(const std::vector<v1::TimelinePart>& parts,
                    const char* what) {
  absl::StatusOr<AssembledTimeline> whole = Assemble(parts);
  EXPECT_EQ(whole.status().code(), absl::StatusCode::kDataLoss)
      << what << ": " << whole.status();
}

TEST(TimelineAssemblyTest, BrokenStreamsAreRefused) {
  ExpectDataLoss({}, "no part");
  ExpectDataLoss({Part(0, 4, 10), Part(4, 4, 10)}, "short of the total");
  ExpectDataLoss({Part(0, 4, 10), Part(5, 5, 10)}, "a gap");
  ExpectDataLoss({Part(0, 4, 10), Part(3, 7, 10)}, "an overlap");
  ExpectDataLoss({Part(0, 4, 10), Part(4, 8, 10)}, "past the total");
  ExpectDataLoss({Part(0, 12, 10)}, "first part past the total");

  v1::TimelinePart late = Part(0, 4, 10);
  late.set_first_frame(2);
  ExpectDataLoss({late}, "first part not at 0");

  v1::TimelinePart no_segments = Part(0, 10, 10);
  no_segments.clear_segments();
  ExpectDataLoss({no_segments}, "no segments");

  v1::TimelinePart gap = Part(0, 10, 10);
  gap.mutable_segments(1)->set_first_frame(6);
  ExpectDataLoss({gap}, "segments not contiguous");

  v1::TimelinePart short_segments = Part(0, 10, 10);
  short_segments.mutable_segments(1)->set_num_frames(4);
  ExpectDataLoss({short_segments}, "segments short of the total");

  v1::TimelinePart other_total = Part(4, 6, 10);
  other_total.set_total_frames(11);
  ExpectDataLoss({Part(0, 4, 10), other_total}, "another total");

  v1::TimelinePart with_segments = Part(4, 6, 10);
  *with_segments.add_segments() = Part(0, 4, 10).segments(0);
  ExpectDataLoss({Part(0, 4, 10), with_segments}, "segments again");

  v1::TimelinePart other_seed = Part(4, 6, 10);
  other_seed.mutable_motion()->set_seed(8);
  ExpectDataLoss({Part(0, 4, 10), other_seed}, "another seed");

  v1::TimelinePart other_model = Part(4, 6, 10);
  other_model.mutable_motion()->set_model_version("v2");
  ExpectDataLoss({Part(0, 4, 10), other_model}, "another model");

  v1::TimelinePart no_rotations = Part(4, 6, 10);
  no_rotations.mutable_motion()->clear_rotations();
  ExpectDataLoss({Part(0, 4, 10), no_rotations}, "rotations dropped");
}

TEST(TimelineAssemblyTest, AMalformedMotionIsRefused) {
  v1::TimelinePart bad = Part(0, 4, 4);
  bad.mutable_motion()->add_joints(1);
  TimelineAssembler assembler;
  EXPECT_EQ(assembler.Add(bad).code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace mugl::client
