#include "model/importer.h"

#include <cstdio>
#include <fstream>

#include "gtest/gtest.h"
#include "model/mugl_net.h"
#include "tests/common/shared_data.h"

namespace mugl {
namespace {

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "/" + name;
}

TEST(ImporterTest, ImportSaveLoadIsIdentical) {
  MUGL_SKIP_WITHOUT_SHARED("model_199.pt");
  auto imported = ImportPublished(SourcesInDirectory(testing::SharedDir()));
  ASSERT_TRUE(imported.ok()) << imported.status();
  const Manifest& m = imported->manifest;
  EXPECT_EQ(m.class_names.size(), 120u);
  EXPECT_EQ(m.class_names[0], "drink water");
  EXPECT_EQ(m.class_num_people[19], 2);
  EXPECT_EQ(m.class_num_people[0], 1);
  EXPECT_EQ(m.class_ntu_action[14], 18);  // label 14 is NTU's A018
  EXPECT_EQ(m.num_viewpoints(), 3);
  EXPECT_FLOAT_EQ(m.length_threshold, 0.975f);
  EXPECT_EQ(m.provenance.kind, "imported");
  EXPECT_EQ(m.provenance.source_sha256,
            "2bc8d236bd144fea11043daa942b913dabf8ce03271962f1fb3349343e756c4a");
  int people_two = 0;
  for (int p : m.class_num_people) people_two += p == 2;
  EXPECT_EQ(people_two, 26);

  const std::string path = TempPath("imported.mugl");
  ASSERT_TRUE(WriteCheckpoint(path, *imported).ok());
  auto loaded = ReadCheckpoint(path);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(ManifestToJson(loaded->manifest), ManifestToJson(m));
  ASSERT_EQ(loaded->weights.size(), imported->weights.size());
  for (size_t i = 0; i < loaded->weights.size(); ++i) {
    EXPECT_EQ(loaded->weights[i].first, imported->weights[i].first);
    EXPECT_TRUE(
        torch::equal(loaded->weights[i].second, imported->weights[i].second))
        << loaded->weights[i].first;
  }
  EXPECT_EQ(ContentChecksum(*loaded), ContentChecksum(*imported));

  // Importing again gives the same bytes: the import is reproducible.
  auto again = ImportPublished(SourcesInDirectory(testing::SharedDir()));
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(ContentChecksum(*again), ContentChecksum(*imported));

  // Load into the network, export, and save again: the same weights.
  MuglNet net;
  ASSERT_TRUE(net->LoadStateDict(loaded->weights).ok());
  StateDict exported = net->ExportStateDict();
  std::map<std::string, torch::Tensor> by_name(exported.begin(),
                                               exported.end());
  for (const auto& [name, tensor] : loaded->weights) {
    ASSERT_TRUE(by_name.count(name)) << name;
    EXPECT_TRUE(torch::equal(by_name[name], tensor.to(by_name[name].dtype())))
        << name;
  }
}

TEST(ImporterTest, MissingOrBrokenSourcesAreClearErrors) {
  ImportSources sources = SourcesInDirectory("/nonexistent-dir");
  auto result = ImportPublished(sources);
  EXPECT_FALSE(result.ok());
  EXPECT_NE(result.status().message().find("/nonexistent-dir"),
            std::string::npos)
      << result.status();

  Manifest manifest;
  EXPECT_FALSE(
      ParseClassTable("label\tntu\tpeople\tname\n0\tA001\t1\n", &manifest)
          .ok());
  EXPECT_FALSE(ParseClassTable("h\n1\tA001\t1\tskip zero\n", &manifest).ok());
  ASSERT_TRUE(ParseClassTable("h\n0\tA001\t1\tdrink water\n1\tA050\t2\tpunch\n",
                              &manifest)
                  .ok());
  EXPECT_EQ(manifest.class_names[1], "punch");
  EXPECT_EQ(manifest.class_ntu_action[1], 50);
}

TEST(ImporterTest, TheReleasesOwnClassListAgreesWithTheTable) {
  MUGL_SKIP_WITHOUT_SHARED("classes.txt");
  ImportSources with_table = SourcesInDirectory(testing::SharedDir());
  ImportSources with_list = with_table;
  with_list.classes_path = testing::SharedFile("classes.txt");
  auto a = ImportPublished(with_table);
  auto b = ImportPublished(with_list);
  ASSERT_TRUE(a.ok() && b.ok()) << b.status();
  EXPECT_EQ(a->manifest.class_names, b->manifest.class_names);
  EXPECT_EQ(a->manifest.class_num_people, b->manifest.class_num_people);
}

TEST(ImporterTest, RefusesWeightsThatAreNotMugl) {
  MUGL_SKIP_WITHOUT_SHARED("model_199.pt");
  ImportSources sources = SourcesInDirectory(testing::SharedDir());
  // A valid zip torch file holding other tensors: the golden vectors.
  sources.weights_path = testing::SharedFile("golden-decode-seed1234.pt");
  auto result = ImportPublished(sources);
  EXPECT_EQ(result.status().code(), absl::StatusCode::kInvalidArgument)
      << result.status();
}

}  // namespace
}  // namespace mugl
