#include "motion/timeline/segment_text.h"

#include <string>

#include "gtest/gtest.h"

namespace mugl {
namespace {

SegmentText Parsed(const std::string& text) {
  absl::StatusOr<SegmentText> segment = ParseSegmentText(text);
  EXPECT_TRUE(segment.ok()) << text << ": " << segment.status();
  return segment.ok() ? *segment : SegmentText{};
}

std::string ErrorOf(const std::string& text) {
  absl::StatusOr<SegmentText> segment = ParseSegmentText(text);
  EXPECT_EQ(segment.status().code(), absl::StatusCode::kInvalidArgument)
      << text;
  return std::string(segment.status().message());
}

TEST(SegmentTextTest, SecondsWithOrWithoutTheUnit) {
  SegmentText s = Parsed("walking towards:4s");
  EXPECT_EQ(s.class_text, "walking towards");
  EXPECT_EQ(s.seconds, 4);
  EXPECT_EQ(s.frames, 0);
  EXPECT_EQ(Parsed("hugging:4.5s").seconds, 4.5);
  EXPECT_EQ(Parsed("hugging:2.5").seconds, 2.5);
  EXPECT_EQ(Parsed("hugging:3").seconds, 3);
  EXPECT_EQ(Parsed("hugging:.5").seconds, 0.5);
  EXPECT_EQ(Parsed("hugging:2.S").seconds, 2);
}

TEST(SegmentTextTest, FramesOfTheOutput) {
  SegmentText s = Parsed("42:30f");
  EXPECT_EQ(s.class_text, "42");
  EXPECT_EQ(s.frames, 30);
  EXPECT_EQ(s.seconds, 0);
  EXPECT_EQ(Parsed("42:7F").frames, 7);
  EXPECT_EQ(Parsed("42:2147483647f").frames, 2147483647);
}

TEST(SegmentTextTest, NoDurationIsTheModelsOwnLength) {
  SegmentText s = Parsed("shaking hands");
  EXPECT_EQ(s.class_text, "shaking hands");
  EXPECT_EQ(s.seconds, 0);
  EXPECT_EQ(s.frames, 0);
  EXPECT_EQ(Parsed("7").class_text, "7");
}

TEST(SegmentTextTest, SpacesAroundThePartsAreDropped) {
  SegmentText s = Parsed("  Hugging  :  3s ");
  EXPECT_EQ(s.class_text, "Hugging");  // the case is for the lookup to fold
  EXPECT_EQ(s.seconds, 3);
  // Only the last ':' separates the duration.
  EXPECT_EQ(Parsed("a:b:2s").class_text, "a:b");
}

TEST(SegmentTextTest, MalformedSegmentsNameTheOptionAndTheText) {
  EXPECT_EQ(ErrorOf("hugging:3x"),
            "--segment \"hugging:3x\": \"3x\" is not a duration (4s, 4.5s or "
            "2.5 for seconds, 30f for frames)");
  EXPECT_EQ(ErrorOf(":3s").rfind("--segment \":3s\": give a class", 0), 0u);
  EXPECT_EQ(ErrorOf("").rfind("--segment \"\": give a class", 0), 0u);
  EXPECT_EQ(
      ErrorOf("hugging:").rfind("--segment \"hugging:\": nothing after", 0),
      0u);
  EXPECT_EQ(ErrorOf("hugging:0s"),
            "--segment \"hugging:0s\": a duration of 0 s; give a positive one");
  EXPECT_EQ(ErrorOf("hugging:0f"),
            "--segment \"hugging:0f\": a duration of 0 frames; give at least "
            "1");
  for (const char* bad :
       {"hugging:-3s", "hugging:+3s", "hugging:1e3", "hugging:inf",
        "hugging:nan", "hugging:2.5f", "hugging:s", "hugging:f", "hugging:1..2",
        "hugging:3 s", "hugging:2147483648f", "hugging:3sf", "hugging:0x10"}) {
    EXPECT_NE(ErrorOf(bad).find("is not a duration"), std::string::npos) << bad;
  }
}

TEST(SegmentTextTest, TheOptionNameIsTheCallers) {
  absl::StatusOr<SegmentText> segment = ParseSegmentText("x:y", "segment 2");
  EXPECT_EQ(segment.status().message().rfind("segment 2 \"x:y\": ", 0), 0u);
}

}  // namespace
}  // namespace mugl
