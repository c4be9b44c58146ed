#include "server/models/version_policy.h"

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace mugl::server {
namespace {

using ::testing::ElementsAre;
using Labels = std::map<std::string, int64_t>;

std::vector<PolicyCandidate> Loadable(std::initializer_list<int64_t> versions) {
  std::vector<PolicyCandidate> out;
  for (int64_t v : versions) out.push_back({v, true});
  return out;
}

TEST(VersionPolicyTest, TheLatestN) {
  EXPECT_THAT(AspiredVersions(Loadable({1, 2, 3}), 1, {}, {}), ElementsAre(3));
  EXPECT_THAT(AspiredVersions(Loadable({3, 1, 2}), 2, {}, {}),
              ElementsAre(2, 3));
  EXPECT_THAT(AspiredVersions(Loadable({1}), 3, {}, {}), ElementsAre(1));
  EXPECT_TRUE(AspiredVersions({}, 1, {}, {}).empty());
}

TEST(VersionPolicyTest, ARefusedVersionDoesNotPushOutTheOneBefore) {
  std::vector<PolicyCandidate> candidates = Loadable({1, 2});
  candidates.push_back({3, false});
  EXPECT_THAT(AspiredVersions(candidates, 1, {}, {}), ElementsAre(2));
}

TEST(VersionPolicyTest, PlusEveryLabelledVersion) {
  EXPECT_THAT(AspiredVersions(Loadable({1, 2, 3, 4}), 1,
                              Labels{{"stable", 2}, {"old", 1}}, {}),
              ElementsAre(1, 2, 4));
  // A label naming a version that is not there or cannot load adds nothing.
  std::vector<PolicyCandidate> candidates = Loadable({1, 2});
  candidates.push_back({3, false});
  EXPECT_THAT(
      AspiredVersions(candidates, 1, Labels{{"stable", 3}, {"x", 9}}, {}),
      ElementsAre(2));
}

TEST(VersionPolicyTest, AServedLabelKeepsItsVersionUntilItMoves) {
  // The file moved stable from 1 to 3, which is still loading: 1 stays.
  EXPECT_THAT(AspiredVersions(Loadable({1, 2, 3}), 1, Labels{{"stable", 3}},
                              Labels{{"stable", 1}}),
              ElementsAre(1, 3));
  // ... unless 1 is gone from the repository.
  EXPECT_THAT(AspiredVersions(Loadable({2, 3}), 1, Labels{{"stable", 3}},
                              Labels{{"stable", 1}}),
              ElementsAre(3));
}

}  // namespace
}  // namespace mugl::server
