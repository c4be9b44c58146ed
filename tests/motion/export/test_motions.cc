#include "tests/motion/export/test_motions.h"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include "model/generator.h"
#include "model/importer.h"
#include "model/random_checkpoint.h"
#include "motion/export/export_context.h"
#include "tests/common/shared_data.h"

namespace mugl::testing {
namespace {

[[noreturn]] void Die(const std::string& what) {
  std::fprintf(stderr, "test_motions: %s\n", what.c_str());
  std::abort();
}

}  // namespace

const Generator& RandomGenerator() {
  static const Generator* const generator = [] {
    absl::StatusOr<Checkpoint> checkpoint =
        MakeRandomCheckpoint(SyntheticManifest("random-export-test"), 11);
    if (!checkpoint.ok()) Die(checkpoint.status().ToString());
    absl::StatusOr<std::unique_ptr<Generator>> made =
        Generator::Create(*checkpoint);
    if (!made.ok()) Die(made.status().ToString());
    return made->release();
  }();
  return *generator;
}

const Generator* PublishedGenerator() {
  static const Generator* const generator = []() -> const Generator* {
    if (!HaveSharedFile(kPublishedWeightsFile)) return nullptr;
    absl::StatusOr<Checkpoint> checkpoint =
        ImportPublished(SourcesInDirectory(SharedDir()));
    if (!checkpoint.ok()) Die(checkpoint.status().ToString());
    absl::StatusOr<std::unique_ptr<Generator>> made =
        Generator::Create(*checkpoint);
    if (!made.ok()) Die(made.status().ToString());
    return made->release();
  }();
  return generator;
}

ExportContext ContextOf(const Generator& generator) {
  absl::StatusOr<ExportContext> context =
      ExportContextFromManifest(generator.manifest());
  if (!context.ok()) Die(context.status().ToString());
  return *context;
}

std::vector<Motion> Generate(const Generator& generator, int class_id,
                             uint64_t seed, int count,
                             const OutputOptions& options,
                             int64_t first_index) {
  absl::StatusOr<std::vector<Motion>> motions = generator.GenerateRequest(
      class_id, seed, count, /*viewpoint=*/0, options, first_index);
  if (!motions.ok()) Die(motions.status().ToString());
  return *motions;
}

int ClassWithPeople(const Generator& generator, int people) {
  const std::vector<int>& counts = generator.manifest().class_num_people;
  for (size_t c = 0; c < counts.size(); ++c) {
    if (counts[c] == people) return static_cast<int>(c);
  }
  Die("no class with that many people");
}

std::string MakeTempDir() {
  // Removed when the test binary exits, unless MUGL_KEEP_TEST_FILES is set
  // (e.g. to look at the HTML test's screenshots).
  static std::vector<std::string>* const made = [] {
    auto* dirs = new std::vector<std::string>;
    std::atexit([] {
      const char* keep = std::getenv("MUGL_KEEP_TEST_FILES");
      if (keep != nullptr && *keep != '\0') return;
      for (const std::string& dir : *made) {
        std::error_code ignored;
        std::filesystem::remove_all(dir, ignored);
      }
    });
    return dirs;
  }();
  const char* base = std::getenv("TMPDIR");
  std::string pattern =
      std::string(base != nullptr && *base != '\0' ? base : "/tmp") +
      "/mugl_export_test_XXXXXX";
  if (mkdtemp(pattern.data()) == nullptr) Die("mkdtemp failed");
  made->push_back(pattern);
  return pattern;
}

std::string ReadFileOrEmpty(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

}  // namespace mugl::testing
