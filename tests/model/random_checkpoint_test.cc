#include "model/random_checkpoint.h"

#include "gtest/gtest.h"
#include "model/generator.h"

namespace mugl {
namespace {

TEST(RandomCheckpointTest, SameSeedSameWeightsAndItGenerates) {
  Manifest manifest = SyntheticManifest("random-test");
  ASSERT_TRUE(ValidateManifest(manifest).ok()) << ValidateManifest(manifest);
  auto a = MakeRandomCheckpoint(manifest, 5);
  auto b = MakeRandomCheckpoint(manifest, 5);
  auto c = MakeRandomCheckpoint(manifest, 6);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  EXPECT_EQ(ContentChecksum(*a), ContentChecksum(*b));
  EXPECT_NE(ContentChecksum(*a), ContentChecksum(*c));

  auto generator = Generator::Create(*a);
  ASSERT_TRUE(generator.ok()) << generator.status();
  auto motions = (*generator)->GenerateRequest(19, 1, 2, 0, OutputOptions{});
  ASSERT_TRUE(motions.ok()) << motions.status();
  EXPECT_EQ((*motions)[0].num_people, 2);
}

}  // namespace
}  // namespace mugl
