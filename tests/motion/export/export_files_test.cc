// The exporters in memory: RenderExportFiles gives the names and bytes of the
// files ExportMotions writes, for every format and for one- and two-person
// motions, with the same checks; BundleExportFiles passes one file through
// and zips several (read back by tests/common/stored_zip_reader.h).
#include "motion/export/export_files.h"

#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "gtest/gtest.h"
#include "motion/export/export_bundle.h"
#include "motion/export/export_context.h"
#include "motion/export/export_format.h"
#include "motion/export/exporter.h"
#include "motion/export/file_stem.h"
#include "motion/motion.h"
#include "tests/common/stored_zip_reader.h"
#include "tests/motion/export/test_motions.h"

namespace mugl {
namespace {

constexpr ExportFormat kFormats[] = {ExportFormat::kJson, ExportFormat::kNpy,
                                     ExportFormat::kBvh, ExportFormat::kHtml};

std::string BaseName(const std::string& path) {
  return path.substr(path.rfind('/') + 1);
}

// RenderExportFiles and ExportMotions agree on `motions` in every format.
void ExpectSameAsWritten(const std::vector<Motion>& motions,
                         const ExportContext& context) {
  for (ExportFormat format : kFormats) {
    SCOPED_TRACE(std::string(ExportFormatName(format)));
    absl::StatusOr<std::vector<ExportFile>> files =
        RenderExportFiles(motions, format, context);
    ASSERT_TRUE(files.ok()) << files.status();
    const std::string dir = testing::MakeTempDir();
    absl::StatusOr<std::vector<std::string>> paths =
        ExportMotions(motions, format, dir, context);
    ASSERT_TRUE(paths.ok()) << paths.status();
    ASSERT_EQ(files->size(), paths->size());
    ASSERT_FALSE(files->empty());
    const std::vector<std::string> names =
        ExportFileNames(motions, format, context);
    ASSERT_EQ(names.size(), files->size());
    for (size_t i = 0; i < files->size(); ++i) {
      const ExportFile& file = (*files)[i];
      EXPECT_EQ(file.name, BaseName((*paths)[i]));
      EXPECT_EQ(file.name, names[i]);
      EXPECT_FALSE(file.bytes.empty()) << file.name;
      EXPECT_EQ(file.bytes, testing::ReadFileOrEmpty((*paths)[i])) << file.name;
      EXPECT_EQ(file.media_type, ExportMediaType(format));
    }
  }
}

TEST(RenderExportFilesTest, SameFilesAsExportMotionsOnePerson) {
  const Generator& generator = testing::RandomGenerator();
  const ExportContext context = testing::ContextOf(generator);
  const int one = testing::ClassWithPeople(generator, 1);
  const std::vector<Motion> motions =
      testing::Generate(generator, one, 5, 2, {});
  ASSERT_EQ(motions[0].num_people, 1);
  ExpectSameAsWritten(motions, context);
  ExpectSameAsWritten({motions[0]}, context);
}

TEST(RenderExportFilesTest, SameFilesAsExportMotionsTwoPeople) {
  const Generator& generator = testing::RandomGenerator();
  const ExportContext context = testing::ContextOf(generator);
  const int two = testing::ClassWithPeople(generator, 2);
  OutputOptions options;
  options.upsample = true;
  const std::vector<Motion> motions =
      testing::Generate(generator, two, 9, 2, options, 3);
  ASSERT_EQ(motions[0].num_people, 2);
  ExpectSameAsWritten(motions, context);
}

TEST(RenderExportFilesTest, SameFilesAsExportMotionsPublishedWeights) {
  const Generator* generator = testing::PublishedGenerator();
  if (generator == nullptr) GTEST_SKIP() << "published weights absent";
  const ExportContext context = testing::ContextOf(*generator);
  ExpectSameAsWritten(
      testing::Generate(*generator, testing::ClassWithPeople(*generator, 2), 7,
                        2, {}),
      context);
}

TEST(RenderExportFilesTest, ChecksAsExportMotions) {
  const Generator& generator = testing::RandomGenerator();
  const ExportContext context = testing::ContextOf(generator);
  std::vector<Motion> motions = testing::Generate(generator, 0, 1, 3, {});

  absl::StatusOr<std::vector<ExportFile>> none =
      RenderExportFiles({}, ExportFormat::kJson, context);
  ASSERT_TRUE(none.ok());
  EXPECT_TRUE(none->empty());

  // A broken motion, BVH without rotations, two motions of one file name:
  // the same code from both, for every format where it applies.
  std::vector<std::pair<std::vector<Motion>, ExportFormat>> cases;
  std::vector<Motion> broken = motions;
  broken[2].trajectory.pop_back();
  for (ExportFormat format : kFormats) cases.emplace_back(broken, format);
  std::vector<Motion> no_rotations = motions;
  no_rotations[1].rotations.clear();
  cases.emplace_back(no_rotations, ExportFormat::kBvh);
  std::vector<Motion> clash = motions;
  clash[2] = clash[0];
  cases.emplace_back(clash, ExportFormat::kJson);
  std::vector<absl::StatusCode> want(4, absl::StatusCode::kInvalidArgument);
  want.push_back(absl::StatusCode::kFailedPrecondition);
  want.push_back(absl::StatusCode::kInvalidArgument);
  for (size_t i = 0; i < cases.size(); ++i) {
    const auto& [input, format] = cases[i];
    const absl::Status rendered =
        RenderExportFiles(input, format, context).status();
    const absl::Status written =
        ExportMotions(input, format, testing::MakeTempDir(), context).status();
    EXPECT_EQ(rendered.code(), want[i]) << i << ": " << rendered;
    EXPECT_EQ(rendered, written) << i;
  }
}

TEST(ExportMediaTypeTest, OnePerFormat) {
  EXPECT_EQ(ExportMediaType(ExportFormat::kJson), "application/json");
  EXPECT_EQ(ExportMediaType(ExportFormat::kNpy), "application/octet-stream");
  EXPECT_EQ(ExportMediaType(ExportFormat::kBvh), "text/plain; charset=utf-8");
  EXPECT_EQ(ExportMediaType(ExportFormat::kHtml), "text/html; charset=utf-8");
}

TEST(BundleExportFilesTest, OneFileAsIs) {
  const Generator& generator = testing::RandomGenerator();
  const ExportContext context = testing::ContextOf(generator);
  const std::vector<Motion> motions = testing::Generate(generator, 0, 1, 1, {});
  absl::StatusOr<std::vector<ExportFile>> files =
      RenderExportFiles(motions, ExportFormat::kHtml, context);
  ASSERT_TRUE(files.ok()) << files.status();
  ASSERT_EQ(files->size(), 1u);
  const ExportFile want = (*files)[0];
  absl::StatusOr<ExportFile> bundle =
      BundleExportFiles(*std::move(files), "ignored");
  ASSERT_TRUE(bundle.ok()) << bundle.status();
  EXPECT_EQ(bundle->name, want.name);
  EXPECT_EQ(bundle->bytes, want.bytes);
  EXPECT_EQ(bundle->media_type, "text/html; charset=utf-8");
}

TEST(BundleExportFilesTest, SeveralFilesAsOneZip) {
  const Generator& generator = testing::RandomGenerator();
  const ExportContext context = testing::ContextOf(generator);
  const int two = testing::ClassWithPeople(generator, 2);
  const std::vector<Motion> motions =
      testing::Generate(generator, two, 7, 2, {});
  absl::StatusOr<std::vector<ExportFile>> files =
      RenderExportFiles(motions, ExportFormat::kBvh, context);
  ASSERT_TRUE(files.ok()) << files.status();
  ASSERT_EQ(files->size(), 4u);  // two people, two motions
  std::vector<std::pair<std::string, std::string>> want;
  for (const ExportFile& file : *files)
    want.emplace_back(file.name, file.bytes);

  const std::string stem = ArchiveFileStem(motions, context);
  absl::StatusOr<ExportFile> bundle =
      BundleExportFiles(*std::move(files), stem);
  ASSERT_TRUE(bundle.ok()) << bundle.status();
  EXPECT_EQ(bundle->name, stem + ".zip");
  EXPECT_EQ(bundle->media_type, "application/zip");
  EXPECT_EQ(testing::ReadStoredZip(bundle->bytes), want);
}

TEST(BundleExportFilesTest, Refusals) {
  const ExportFile a{"a.json", "{}", "application/json"};
  const ExportFile b{"b.json", "[]", "application/json"};
  EXPECT_EQ(BundleExportFiles({}, "motions").status().code(),
            absl::StatusCode::kInvalidArgument);
  for (const std::string& stem :
       {std::string(), std::string("."), std::string(".."), std::string("a/b"),
        std::string("a\\b"), std::string("a\0b", 3)}) {
    EXPECT_EQ(BundleExportFiles({a, b}, stem).status().code(),
              absl::StatusCode::kInvalidArgument)
        << stem;
    EXPECT_EQ(BundleExportFiles({a}, stem).status().code(),
              absl::StatusCode::kInvalidArgument)
        << stem;
  }
  EXPECT_EQ(BundleExportFiles({a, a}, "motions").status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(
      BundleExportFiles({a, {"../b.json", "[]", "application/json"}}, "motions")
          .status()
          .code(),
      absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace mugl
