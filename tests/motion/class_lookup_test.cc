#include "motion/class_lookup.h"

#include <string>
#include <vector>

#include "absl/strings/str_format.h"
#include "gmock/gmock.h"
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

// Names as a real checkpoint spells them, in its id order.
ClassLookup RealClasses() {
  return ClassLookup(
      {"drink water", "eat meal/snack", "drop", "throw", "hand waving",
       "kicking something", "jump up", "take off a hat/cap", "take off jacket",
       "shake head", "hush (quiet)", "punching/slapping other person",
       "hugging other person", "shake hands", "walking towards each other",
       "walking apart from each other", "put on a hat/cap"});
}

TEST(ClassLookupTest, NamesSharingAWordOrPrefixComeBeforeNearerSpellings) {
  ClassLookup lookup = RealClasses();
  // "hush", "drop" and "throw" are nearer by edit distance alone.
  EXPECT_EQ(lookup.Closest("hugs", 1)[0], "hugging other person");
  EXPECT_EQ(lookup.Closest("  HUGS ", 1)[0], "hugging other person");
  EXPECT_EQ(lookup.Closest("hug", 1)[0], "hugging other person");
  EXPECT_EQ(lookup.Closest("wave", 1)[0], "hand waving");
  EXPECT_EQ(lookup.Closest("Waves", 1)[0], "hand waving");
  EXPECT_EQ(lookup.Closest("drinking", 1)[0], "drink water");
  EXPECT_EQ(lookup.Closest("snack", 1)[0], "eat meal/snack");
  EXPECT_EQ(lookup.Closest("punch", 1)[0], "punching/slapping other person");
  EXPECT_EQ(lookup.Closest("slap", 1)[0], "punching/slapping other person");
  EXPECT_EQ(lookup.Closest("kick", 1)[0], "kicking something");
  EXPECT_EQ(lookup.Closest("jumping", 1)[0], "jump up");
  EXPECT_EQ(lookup.Closest("thro", 1)[0], "throw");
  // The unknown class message leads with it too.
  auto result = lookup.Resolve("hugs");
  ASSERT_FALSE(result.ok());
  EXPECT_NE(result.status().message().find("closest: 'hugging other person'"),
            std::string::npos)
      << result.status();
}

TEST(ClassLookupTest, MoreSharedWordsComeFirst) {
  ClassLookup lookup = RealClasses();
  // "take off jacket" is nearer by edit distance but shares no "hat".
  EXPECT_THAT(lookup.Closest("take off hat", 2),
              ::testing::ElementsAre("take off a hat/cap", "take off jacket"));
  EXPECT_EQ(lookup.Closest("put on hat", 1)[0], "put on a hat/cap");
  EXPECT_EQ(lookup.Closest("walk towards", 1)[0], "walking towards each other");
  EXPECT_EQ(lookup.Closest("walking apart", 1)[0],
            "walking apart from each other");
  EXPECT_EQ(lookup.Closest("shake hand", 1)[0], "shake hands");
}

TEST(ClassLookupTest, EqualWordsComeBeforePrefixes) {
  ClassLookup lookup({"capitulate", "put on a hat_cap", "throw up cap_hat"});
  // "capitulate" is nearer by edit distance and starts with "cap".
  EXPECT_THAT(lookup.Closest("cap", 2),
              ::testing::ElementsAre("put on a hat_cap", "throw up cap_hat"));
  EXPECT_EQ(lookup.Closest("capit", 1)[0], "capitulate");
}

TEST(ClassLookupTest, ShortNameWordsDoNotMatchLongerQueryWords) {
  // "a" and "on" start "apart" and "one" but share less than 3 characters.
  ClassLookup lookup(
      {"take off a hat/cap", "put on a hat/cap", "walk apart", "one leg jump"});
  EXPECT_EQ(lookup.Closest("apart", 1)[0], "walk apart");
  EXPECT_EQ(lookup.Closest("ones", 1)[0], "one leg jump");
}

TEST(ClassLookupTest, TiesAreInIdOrder) {
  ClassLookup lookup = RealClasses();
  // Both share "shake" and contain the query, as near as each other.
  EXPECT_THAT(lookup.Closest("shake", 2),
              ::testing::ElementsAre("shake head", "shake hands"));
  ClassLookup reversed({"shake hands", "shake head"});
  EXPECT_THAT(reversed.Closest("shake", 2),
              ::testing::ElementsAre("shake hands", "shake head"));
}

TEST(ClassLookupTest, TyposWithNoSharedWordStillFindTheNearest) {
  ClassLookup lookup = RealClasses();
  EXPECT_EQ(lookup.Closest("huging other person", 1)[0],
            "hugging other person");
  EXPECT_EQ(lookup.Closest("trow", 1)[0], "throw");
  EXPECT_EQ(lookup.Closest("", 1).size(), 1u);
  EXPECT_EQ(lookup.Closest("?!", 1).size(), 1u);
  EXPECT_TRUE(lookup.Closest("hugs", 0).empty());
  EXPECT_EQ(lookup.Closest("hugs", 100).size(), 17u);
}

TEST(ClassLookupTest, NumberedNamesSuggestTheSameNumber) {
  // As the test checkpoints name their classes.
  std::vector<std::string> names;
  for (int i = 0; i < 120; ++i)
    names.push_back(absl::StrFormat("class_%03d", i));
  ClassLookup lookup(names);
  EXPECT_EQ(lookup.Closest("clas_017", 3)[0], "class_017");
  EXPECT_EQ(lookup.Closest("clas_003", 3)[0], "class_003");
  EXPECT_EQ(lookup.Closest("class 17", 1)[0], "class_017");
  EXPECT_EQ(lookup.Closest("CLASS_117", 1)[0], "class_117");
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
