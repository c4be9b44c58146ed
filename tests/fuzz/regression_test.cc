// Replays every input kept in fuzz/regressions/<fuzzer>/ (crashes the fuzzers
// once found, since fixed) through the same parsers, so they stay fixed.
#include <dirent.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "absl/time/clock.h"
#include "gtest/gtest.h"
#include "model/checkpoint.h"
#include "model/generator.h"
#include "model/random_checkpoint.h"
#include "model/torch_file_reader.h"
#include "motion/manifest.h"
#include "motion/npy.h"
#include "mugl/v1/motion.pb.h"
#include "server/core/proto_conversion.h"
#include "server/core/request_validation.h"
#include "server/models/loaded_model.h"
#include "train/dataset.h"
#include "train/smplx_manifest.h"
#include "train/smplx_motion_file.h"

namespace mugl {
namespace {

std::vector<std::string> Inputs(const std::string& fuzzer) {
  const std::string dir =
      std::string(MUGL_SOURCE_DIR) + "/fuzz/regressions/" + fuzzer;
  std::vector<std::string> paths;
  if (DIR* d = opendir(dir.c_str())) {
    while (dirent* entry = readdir(d)) {
      const std::string name = entry->d_name;
      if (name[0] != '.') paths.push_back(dir + "/" + name);
    }
    closedir(d);
  }
  return paths;
}

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

TEST(FuzzRegressionTest, TorchFiles) {
  for (const std::string& path : Inputs("torch_file_fuzzer")) {
    SCOPED_TRACE(path);
    (void)ParseTorchStateDict(Slurp(path));
  }
}

TEST(FuzzRegressionTest, Npy) {
  for (const std::string& path : Inputs("npy_fuzzer")) {
    SCOPED_TRACE(path);
    auto array = ParseNpy(Slurp(path));
    if (array.ok()) (void)NpyAsFloats(*array);
  }
}

TEST(FuzzRegressionTest, Checkpoints) {
  for (const std::string& path : Inputs("checkpoint_fuzzer")) {
    SCOPED_TRACE(path);
    (void)ParseCheckpoint(Slurp(path));
  }
}

// As fuzz/smplx_dataset_fuzzer.cc: mugl-dataset's manifest and motion-file
// parsers.
TEST(FuzzRegressionTest, SmplxManifestsAndMotionFiles) {
  for (const std::string& path : Inputs("smplx_dataset_fuzzer")) {
    SCOPED_TRACE(path);
    const std::string bytes = Slurp(path);
    (void)ParseSmplxManifest(bytes, path, "");
    (void)ParseSmplxMotionFile(bytes, path);
  }
}

TEST(FuzzRegressionTest, Manifests) {
  for (const std::string& path : Inputs("manifest_fuzzer")) {
    SCOPED_TRACE(path);
    (void)ParseManifestJson(Slurp(path));
  }
}

// As fuzz/dataset_fuzzer.cc: the bytes as a file, read back; what is
// accepted passes validation again and peeks to the same size.
TEST(FuzzRegressionTest, Datasets) {
  const std::string scratch = ::testing::TempDir() + "/regression_test_" +
                              std::to_string(getpid()) + ".h5";
  for (const std::string& path : Inputs("dataset_fuzzer")) {
    SCOPED_TRACE(path);
    {
      std::ofstream out(scratch, std::ios::binary | std::ios::trunc);
      out << Slurp(path);
    }
    absl::StatusOr<int64_t> peeked = PeekMotionDatasetSize(scratch);
    absl::StatusOr<MotionDataset> dataset = ReadMotionDataset(scratch);
    if (dataset.ok()) {
      EXPECT_TRUE(ValidateMotionDataset(*dataset).ok());
      ASSERT_TRUE(peeked.ok());
      EXPECT_EQ(*peeked, dataset->size);
    }
  }
  std::remove(scratch.c_str());
}

// As fuzz/request_fuzzer.cc: GenerateRequest bytes through parsing, the
// server's validation against a random model of the published architecture,
// and for an accepted request its first motion as a Motion message.
TEST(FuzzRegressionTest, Requests) {
  absl::StatusOr<Checkpoint> checkpoint =
      MakeRandomCheckpoint(SyntheticManifest("fuzz-random"), /*seed=*/1);
  ASSERT_TRUE(checkpoint.ok()) << checkpoint.status();
  GeneratorOptions options;
  options.num_threads = 1;
  absl::StatusOr<std::unique_ptr<Generator>> generator =
      Generator::Create(*checkpoint, options);
  ASSERT_TRUE(generator.ok()) << generator.status();
  const server::LoadedModel model(std::move(*generator), "fuzz", absl::Now(),
                                  1);
  server::RequestLimits limits;
  limits.max_count = 256;
  for (const std::string& path : Inputs("request_fuzzer")) {
    SCOPED_TRACE(path);
    const std::string bytes = Slurp(path);
    v1::GenerateRequest request;
    if (!request.ParseFromString(bytes)) continue;
    absl::StatusOr<server::GenerationRequest> valid =
        server::ValidateGenerateRequest(request, model, limits,
                                        [] { return uint64_t{7}; });
    if (!valid.ok()) {
      EXPECT_EQ(valid.status().code(), absl::StatusCode::kInvalidArgument);
      EXPECT_FALSE(valid.status().message().empty());
      continue;
    }
    EXPECT_GE(valid->count, 1);
    EXPECT_LE(valid->count, limits.max_count);
    EXPECT_NE(valid->seed, 0u);
    absl::StatusOr<std::vector<Motion>> motions =
        model.generator->GenerateRequest(valid->class_id, valid->seed, 1,
                                         valid->viewpoint, valid->options);
    ASSERT_TRUE(motions.ok()) << motions.status();
    ASSERT_EQ(motions->size(), 1u);
    v1::Motion message;
    server::MotionToProto(motions->front(), model, valid->viewpoint,
                          valid->options, &message);
    EXPECT_GT(message.ByteSizeLong(), 0u);
  }
}

}  // namespace
}  // namespace mugl
