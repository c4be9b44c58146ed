#include "motion/class_lookup.h"

#include "gtest/gtest.h"

namespace mugl {
namespace {

ClassLookup Classes() {
  return ClassLookup({"drink water", "hand waving", "hugging", "punch_slap",
                      "walking towards"});
}

TEST(ClassLookupTest, ResolvesIdsAndNamesIgnoringCase) {
  ClassLookup lookup = Classes();
  EXPECT_EQ(*lookup.Resolve("2"), 2);
  EXPECT_EQ(*lookup.Resolve("  HuGGing "), 2);
  EXPECT_EQ(*lookup.Resolve("Walking Towards"), 4);
  EXPECT_EQ(lookup.FindByName("hug"), std::nullopt);
}

TEST(ClassLookupTest, UnknownNamesSuggestTheClosest) {
  ClassLookup lookup = Classes();
  auto result = lookup.Resolve("huging", "class_name");
  ASSERT_FALSE(result.ok());
  EXPECT_EQ(result.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(result.status().message().find("class_name"), std::string::npos);
  EXPECT_NE(result.status().message().find("'hugging'"), std::string::npos);
  EXPECT_EQ(lookup.Closest("waving", 1)[0], "hand waving");
  EXPECT_EQ(lookup.Closest("walking", 1)[0], "walking towards");
}

TEST(ClassLookupTest, OutOfRangeIdsAreRefused) {
  ClassLookup lookup = Classes();
  EXPECT_FALSE(lookup.Resolve("5").ok());
  EXPECT_FALSE(lookup.Resolve("99999999999999999999").ok());
  EXPECT_FALSE(lookup.Resolve("").ok());
}

TEST(EditDistanceTest, Basics) {
  EXPECT_EQ(CaseInsensitiveEditDistance("", "abc"), 3);
  EXPECT_EQ(CaseInsensitiveEditDistance("Kitten", "sitting"), 3);
  EXPECT_EQ(CaseInsensitiveEditDistance("ABC", "abc"), 0);
}

}  // namespace
}  // namespace mugl
