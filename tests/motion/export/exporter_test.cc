// ExportMotions end to end: the files and paths of every format, identical
// bytes for the same motions generated twice (as mugl-client and mugl-sample
// will), and the checks made before anything is written.
#include "motion/export/exporter.h"

#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "gtest/gtest.h"
#include "motion/export/export_context.h"
#include "motion/export/export_format.h"
#include "motion/export/file_stem.h"
#include "motion/motion.h"
#include "tests/motion/export/test_motions.h"

namespace mugl {
namespace {

constexpr ExportFormat kFormats[] = {ExportFormat::kJson, ExportFormat::kNpy,
                                     ExportFormat::kBvh,  ExportFormat::kHtml,
                                     ExportFormat::kGltf, ExportFormat::kGlb};

std::vector<std::string> FilesIn(const std::string& dir) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    names.push_back(entry.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

TEST(ExporterTest, WritesTheNamedFilesOfEveryFormat) {
  const Generator& generator = testing::RandomGenerator();
  const ExportContext context = testing::ContextOf(generator);
  const int two = testing::ClassWithPeople(generator, 2);
  const std::vector<Motion> motions =
      testing::Generate(generator, two, 7, 2, {});
  const std::string stem = MotionFileStem(motions[0], context);
  const std::string stem1 = MotionFileStem(motions[1], context);
  ASSERT_EQ(stem, "class_0" + std::to_string(two) + "_seed7_0000");

  const std::vector<std::vector<std::string>> want = {
      {stem + ".json", stem1 + ".json"},
      {ArchiveFileStem(motions, context) + ".npz"},
      {stem + "_p1.bvh", stem + "_p2.bvh", stem1 + "_p1.bvh",
       stem1 + "_p2.bvh"},
      {stem + ".html", stem1 + ".html"},
      {stem + ".gltf", stem1 + ".gltf"},
      {stem + ".glb", stem1 + ".glb"}};
  for (int f = 0; f < 6; ++f) {
    // A folder that does not exist yet, two levels deep.
    const std::string dir = testing::MakeTempDir() + "/out/motions";
    absl::StatusOr<std::vector<std::string>> paths =
        ExportMotions(motions, kFormats[f], dir, context);
    ASSERT_TRUE(paths.ok()) << paths.status();
    EXPECT_EQ(ExportFileNames(motions, kFormats[f], context), want[f]);
    std::vector<std::string> want_paths;
    for (const std::string& name : want[f])
      want_paths.push_back(dir + "/" + name);
    EXPECT_EQ(*paths, want_paths);
    std::vector<std::string> sorted = want[f];
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(FilesIn(dir), sorted) << "no stray temporaries";
    for (const std::string& path : *paths) {
      EXPECT_FALSE(testing::ReadFileOrEmpty(path).empty()) << path;
    }
  }
}

TEST(ExporterTest, SameMotionsGiveIdenticalFiles) {
  const Generator& generator = testing::RandomGenerator();
  const ExportContext context = testing::ContextOf(generator);
  OutputOptions options;
  options.upsample = true;
  // Generated twice, as the client (from the server) and mugl-sample would.
  const std::vector<Motion> a = testing::Generate(generator, 3, 42, 2, options);
  const std::vector<Motion> b = testing::Generate(generator, 3, 42, 2, options);
  for (ExportFormat format : kFormats) {
    const std::string dir_a = testing::MakeTempDir();
    const std::string dir_b = testing::MakeTempDir();
    auto paths_a = ExportMotions(a, format, dir_a, context);
    auto paths_b = ExportMotions(b, format, dir_b, context);
    ASSERT_TRUE(paths_a.ok() && paths_b.ok());
    ASSERT_EQ(paths_a->size(), paths_b->size());
    for (size_t i = 0; i < paths_a->size(); ++i) {
      EXPECT_EQ(testing::ReadFileOrEmpty((*paths_a)[i]),
                testing::ReadFileOrEmpty((*paths_b)[i]))
          << (*paths_a)[i];
    }
    // Writing again over the same files gives the same bytes.
    const std::string first = testing::ReadFileOrEmpty((*paths_a)[0]);
    ASSERT_TRUE(ExportMotions(a, format, dir_a, context).ok());
    EXPECT_EQ(testing::ReadFileOrEmpty((*paths_a)[0]), first);
  }
}

TEST(ExporterTest, ChecksBeforeWriting) {
  const Generator& generator = testing::RandomGenerator();
  const ExportContext context = testing::ContextOf(generator);
  std::vector<Motion> motions = testing::Generate(generator, 0, 1, 3, {});

  // Nothing to write.
  const std::string empty_dir = testing::MakeTempDir();
  absl::StatusOr<std::vector<std::string>> none =
      ExportMotions({}, ExportFormat::kJson, empty_dir, context);
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());
  EXPECT_TRUE(FilesIn(empty_dir).empty());

  // A bad last motion: nothing is written, not even the good ones.
  motions[2].trajectory.pop_back();
  for (ExportFormat format : kFormats) {
    const std::string dir = testing::MakeTempDir();
    EXPECT_EQ(ExportMotions(motions, format, dir, context).status().code(),
              absl::StatusCode::kInvalidArgument);
    EXPECT_TRUE(FilesIn(dir).empty());
  }
  // Two motions that would share a file name.
  motions[2] = motions[0];
  const std::string dir = testing::MakeTempDir();
  absl::StatusOr<std::vector<std::string>> clash =
      ExportMotions(motions, ExportFormat::kJson, dir, context);
  EXPECT_EQ(clash.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(clash.status().message().find("same class, seed and index"),
            std::string::npos);
  EXPECT_TRUE(FilesIn(dir).empty());

  // An output path that is a file.
  const std::string file = testing::MakeTempDir() + "/file";
  std::fclose(std::fopen(file.c_str(), "w"));
  EXPECT_EQ(
      ExportMotions({motions.data(), 1}, ExportFormat::kJson, file, context)
          .status()
          .code(),
      absl::StatusCode::kInternal);
}

}  // namespace
}  // namespace mugl
