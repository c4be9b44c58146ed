#include "motion/model_repository_layout.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace mugl {
namespace {

namespace fs = std::filesystem;
using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::Pair;
using ::testing::SizeIs;
using ::testing::UnorderedElementsAre;

class ModelRepositoryLayoutTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ =
        fs::path(::testing::TempDir()) /
        absl::StrCat(
            "repo_layout_", ::getpid(), "_",
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }

  void Write(const fs::path& relative, const std::string& text) {
    fs::create_directories((root_ / relative).parent_path());
    std::ofstream(root_ / relative) << text;
  }

  fs::path root_;
};

TEST(ModelNameTest, AcceptsAndRefuses) {
  EXPECT_TRUE(ValidateModelName("mugl").ok());
  EXPECT_TRUE(ValidateModelName("mugl-fine_tuned.v2").ok());
  EXPECT_FALSE(ValidateModelName("").ok());
  EXPECT_FALSE(ValidateModelName(".hidden").ok());
  EXPECT_FALSE(ValidateModelName("a/b").ok());
  EXPECT_FALSE(ValidateModelName("a b").ok());
  EXPECT_FALSE(ValidateModelName(std::string(129, 'a')).ok());
  EXPECT_THAT(std::string(ValidateModelName("../x").message()),
              HasSubstr("model:"));
}

TEST(VersionNameTest, OnlyPlainPositiveIntegers) {
  EXPECT_EQ(ParseVersionDirectoryName("1"), 1);
  EXPECT_EQ(ParseVersionDirectoryName("42"), 42);
  EXPECT_EQ(ParseVersionDirectoryName("9223372036854775807"),
            9223372036854775807);
  EXPECT_FALSE(ParseVersionDirectoryName("0").has_value());
  EXPECT_FALSE(ParseVersionDirectoryName("007").has_value());
  EXPECT_FALSE(ParseVersionDirectoryName("-1").has_value());
  EXPECT_FALSE(ParseVersionDirectoryName("+1").has_value());
  EXPECT_FALSE(ParseVersionDirectoryName("1a").has_value());
  EXPECT_FALSE(ParseVersionDirectoryName("9223372036854775808").has_value());
  EXPECT_FALSE(ParseVersionDirectoryName("").has_value());
}

TEST(LabelsFileTest, ParsesCommentsAndBlankLines) {
  absl::StatusOr<std::map<std::string, int64_t>> labels =
      ParseLabelsFile("# rollout\nstable 3\n\n  canary\t4  # new\n");
  ASSERT_TRUE(labels.ok()) << labels.status();
  EXPECT_THAT(*labels, ElementsAre(Pair("canary", 4), Pair("stable", 3)));
  EXPECT_EQ(*ParseLabelsFile(FormatLabelsFile(*labels)), *labels);
}

TEST(LabelsFileTest, RefusesMalformedLinesNamingThem) {
  EXPECT_THAT(
      std::string(ParseLabelsFile("stable 3\nstable 4\n").status().message()),
      HasSubstr("line 2"));
  EXPECT_FALSE(ParseLabelsFile("stable\n").ok());
  EXPECT_FALSE(ParseLabelsFile("stable 3 4\n").ok());
  EXPECT_FALSE(ParseLabelsFile("stable zero\n").ok());
  EXPECT_FALSE(ParseLabelsFile("stable 0\n").ok());
  // A label that reads as a number would be ambiguous with a version.
  EXPECT_FALSE(ParseLabelsFile("3 4\n").ok());
  EXPECT_FALSE(ParseLabelsFile("sta/ble 4\n").ok());
}

TEST_F(ModelRepositoryLayoutTest, ScansModelsVersionsAndLabels) {
  Write("mugl/1/model.mugl", "one");
  Write("mugl/3/any-name.mugl", "three!");
  Write("mugl/2/README", "no checkpoint here");
  Write("mugl/4/a.mugl", "a");
  Write("mugl/4/b.mugl", "b");
  Write("mugl/007/model.mugl", "not a version");
  Write("mugl/.staging-abc/model.mugl", "being written");
  Write("mugl/labels", "stable 1\ncanary 3\n");
  Write("other/1/model.mugl", "x");
  Write("other/labels", "this is not a labels file\n");
  Write(".hidden/1/model.mugl", "x");
  Write("notes.txt", "a file at the top is ignored");

  absl::StatusOr<std::vector<RepositoryModel>> models =
      ScanModelRepository(root_.string());
  ASSERT_TRUE(models.ok()) << models.status();
  ASSERT_THAT(*models, SizeIs(2));
  const RepositoryModel& mugl = (*models)[0];
  EXPECT_EQ(mugl.name, "mugl");
  ASSERT_THAT(mugl.versions, SizeIs(4));
  EXPECT_EQ(mugl.versions[0].version, 1);
  EXPECT_EQ(mugl.versions[0].checkpoint_path,
            (root_ / "mugl/1/model.mugl").string());
  EXPECT_EQ(mugl.versions[0].fingerprint.size, 3);
  EXPECT_TRUE(mugl.versions[0].problem.empty());
  EXPECT_EQ(mugl.versions[1].version, 2);
  EXPECT_TRUE(mugl.versions[1].checkpoint_path.empty());
  EXPECT_THAT(mugl.versions[1].problem, HasSubstr("no *.mugl checkpoint"));
  EXPECT_EQ(mugl.versions[2].version, 3);
  EXPECT_EQ(mugl.versions[2].fingerprint.size, 6);
  EXPECT_THAT(mugl.versions[3].problem, HasSubstr("more than one"));
  EXPECT_TRUE(mugl.has_labels_file);
  EXPECT_THAT(mugl.labels,
              UnorderedElementsAre(Pair("stable", 1), Pair("canary", 3)));
  const RepositoryModel& other = (*models)[1];
  EXPECT_EQ(other.name, "other");
  EXPECT_TRUE(other.labels.empty());
  EXPECT_THAT(other.labels_error, HasSubstr("line 1"));
}

TEST_F(ModelRepositoryLayoutTest, FingerprintChangesWhenTheFileDoes) {
  Write("m/1/model.mugl", "short");
  const FileFingerprint before =
      (*ScanModelRepository(root_.string()))[0].versions[0].fingerprint;
  Write("m/1/model.mugl", "a longer content");
  const FileFingerprint after =
      (*ScanModelRepository(root_.string()))[0].versions[0].fingerprint;
  EXPECT_NE(before, after);
}

TEST_F(ModelRepositoryLayoutTest, MissingOrFileRootIsAnError) {
  EXPECT_EQ(ScanModelRepository((root_ / "absent").string()).status().code(),
            absl::StatusCode::kNotFound);
  Write("file", "x");
  EXPECT_EQ(ScanModelRepository((root_ / "file").string()).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST_F(ModelRepositoryLayoutTest, AddVersionTakesTheNextNumberAtomically) {
  Write("source.mugl", "checkpoint bytes");
  Write("m/7/model.mugl", "old");
  absl::StatusOr<int64_t> version =
      AddVersionFromFile(root_.string(), "m", (root_ / "source.mugl").string());
  ASSERT_TRUE(version.ok()) << version.status();
  EXPECT_EQ(*version, 8);
  std::ifstream in(root_ / "m/8/model.mugl");
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}),
            "checkpoint bytes");
  // A new model starts at version 1; nothing staged is left behind.
  EXPECT_EQ(*AddVersionFromFile(root_.string(), "fresh",
                                (root_ / "source.mugl").string()),
            1);
  for (const auto& entry : fs::directory_iterator(root_ / "m")) {
    EXPECT_NE(entry.path().filename().string().rfind(".staging", 0), 0u)
        << entry.path();
  }
}

TEST_F(ModelRepositoryLayoutTest, NeverRenamesOntoAnExistingVersion) {
  Write("source.mugl", "new");
  // Someone is copying version 2 by hand: its directory exists, still empty.
  fs::create_directories(root_ / "m/2");
  Write("m/1/model.mugl", "one");
  EXPECT_EQ(*AddVersionFromFile(root_.string(), "m",
                                (root_ / "source.mugl").string()),
            3);
  EXPECT_TRUE(fs::is_empty(root_ / "m/2"));
}

TEST_F(ModelRepositoryLayoutTest, ConcurrentWritersGetDistinctVersions) {
  Write("source.mugl", "bytes");
  std::vector<int64_t> versions(8);
  std::vector<std::thread> threads;
  for (int i = 0; i < 8; ++i) {
    threads.emplace_back([&, i] {
      absl::StatusOr<int64_t> v = AddVersionFromFile(
          root_.string(), "m", (root_ / "source.mugl").string());
      versions[i] = v.ok() ? *v : -1;
    });
  }
  for (std::thread& t : threads) t.join();
  std::sort(versions.begin(), versions.end());
  EXPECT_THAT(versions, ElementsAre(1, 2, 3, 4, 5, 6, 7, 8));
}

TEST_F(ModelRepositoryLayoutTest, StagedVersionNotCommittedLeavesNothing) {
  {
    absl::StatusOr<StagedVersion> staged =
        StagedVersion::Create(root_.string(), "m");
    ASSERT_TRUE(staged.ok()) << staged.status();
    std::ofstream(staged->checkpoint_path()) << "half";
  }
  EXPECT_TRUE(fs::is_empty(root_ / "m"));
  EXPECT_EQ(StagedVersion::Create(root_.string(), "../escape").status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST_F(ModelRepositoryLayoutTest, WritesLabelsFile) {
  ASSERT_TRUE(WriteLabelsFile(root_.string(), "m", {{"stable", 2}}).ok());
  std::ifstream in(root_ / "m" / kLabelsFileName);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), "stable 2\n");
  EXPECT_FALSE(WriteLabelsFile(root_.string(), "m", {{"9", 2}}).ok());
}

}  // namespace
}  // namespace mugl
