#include "motion/timeline/timeline_spec.h"

#include <cmath>
#include <limits>
#include <string>

#include "gtest/gtest.h"

namespace mugl {
namespace {

TimelineSpec ThreeSegments() {
  TimelineSpec spec;
  spec.segments = {{58, 4.0, 0}, {55, 0, 30}, {9, 0, 0}};
  return spec;
}

std::string ErrorOf(const TimelineSpec& spec,
                    const TimelineLimits& limits = {}) {
  absl::Status status = ValidateTimelineSpec(spec, limits, 120);
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << status;
  return std::string(status.message());
}

TEST(TimelineSpecTest, AcceptsSecondsFramesAndOwnLength) {
  EXPECT_TRUE(ValidateTimelineSpec(ThreeSegments(), {}, 120).ok());
}

TEST(TimelineSpecTest, NamesTheBadSegment) {
  TimelineSpec spec = ThreeSegments();
  spec.segments[2].seconds = -1;
  EXPECT_EQ(ErrorOf(spec), "segments[2]: duration -1 s is not positive");
  spec = ThreeSegments();
  spec.segments[1].frames = -3;
  EXPECT_EQ(ErrorOf(spec), "segments[1]: duration -3 frames is not positive");
  spec = ThreeSegments();
  spec.segments[0].class_id = 120;
  EXPECT_EQ(ErrorOf(spec).rfind("segments[0]: unknown class id 120", 0), 0u);
  spec = ThreeSegments();
  spec.segments[0].class_id = -1;
  EXPECT_EQ(ErrorOf(spec).rfind("segments[0]: unknown class id -1", 0), 0u);
  spec = ThreeSegments();
  spec.segments[1].seconds = 2;
  EXPECT_EQ(ErrorOf(spec).rfind("segments[1]: give seconds or frames", 0), 0u);
  spec = ThreeSegments();
  spec.segments[0].seconds = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(ErrorOf(spec).rfind("segments[0]: duration nan s is not finite", 0),
            0u);
  spec = ThreeSegments();
  spec.segments[0].seconds = 0.05;
  EXPECT_NE(ErrorOf(spec).find("shorter than one native frame"),
            std::string::npos);
}

TEST(TimelineSpecTest, SegmentCountAndTotalLimits) {
  TimelineSpec spec;
  EXPECT_EQ(ErrorOf(spec), "segments: at least one segment is required");
  for (int i = 0; i < 17; ++i) spec.segments.push_back({1, 1.0, 0});
  EXPECT_EQ(ErrorOf(spec), "segments: 17 segments, at most 16");
  spec.segments.resize(3);
  spec.segments[0].seconds = 119;
  EXPECT_EQ(ErrorOf(spec).rfind("segments: 121 s in total, at most 120 s", 0),
            0u);
  TimelineLimits limits;
  limits.max_seconds = 10;
  spec = ThreeSegments();  // 4 s + 30 frames (4 s) + the window (8.53 s)
  EXPECT_EQ(ErrorOf(spec, limits).rfind("segments: 16.5", 0), 0u);
}

TEST(TimelineSpecTest, FramesAtTheOutputRate) {
  OutputOptions native, upsampled;
  upsampled.upsample = true;
  EXPECT_DOUBLE_EQ(TimelineOutputFps(native), 7.5);
  EXPECT_DOUBLE_EQ(TimelineOutputFps(upsampled), 30.0);
  const TimelineSegment four_seconds{0, 4.0, 0};
  EXPECT_EQ(SegmentOutputFrames(four_seconds, native), 30);
  EXPECT_EQ(SegmentOutputFrames(four_seconds, upsampled), 120);
  EXPECT_EQ(SegmentNativeFramesEstimate(four_seconds, upsampled), 30);
  EXPECT_EQ(SegmentOutputFrames({0, 0.5, 0}, native), 4);  // 3.75 rounds up
  EXPECT_EQ(SegmentOutputFrames({0, 0, 7}, upsampled), 7);
  EXPECT_EQ(SegmentOutputFrames({0, 0, 0}, upsampled), 0);
}

}  // namespace
}  // namespace mugl
