// mugl-train --repository DIR --model NAME: a tiny run's final checkpoint
// becomes the next version of DIR/NAME (written through a StagedVersion, so
// only whole versions appear), byte for byte the checkpoint training wrote,
// through the library and through the built tool.
#include "train/repository_publish.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <string>
#include <vector>

#include "model/checkpoint.h"
#include "model/generator.h"
#include "model/random_checkpoint.h"
#include "motion/model_repository_layout.h"
#include "tests/common/run_shell.h"
#include "tests/train/tiny_training_data.h"
#include "train/dataset_distill.h"
#include "train/trainer.h"

namespace mugl {
namespace {

std::string Dir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/repository_publish_test_" +
                          std::to_string(getpid()) + "_" + name;
  mkdir(dir.c_str(), 0755);
  return dir;
}

// A small training file distilled from a random teacher, as trainer_test.
const std::string& DataFile() {
  static const std::string* path = [] {
    auto* p = new std::string(Dir("data") + "/data.h5");
    WriteTinyTrainingData(*p, 5);
    return p;
  }();
  return *path;
}

// A finished one-epoch run in `out`; returns its final checkpoint.
std::string TinyRun(const std::string& out) {
  TrainOptions o;
  o.data_path = DataFile();
  o.out_dir = out;
  o.batch_size = 8;
  o.epochs = 1;
  o.threads = 1;
  o.seed = 17;
  o.save_every = 0;
  auto trainer = Trainer::Create(o);
  EXPECT_TRUE(trainer.ok()) << trainer.status();
  absl::StatusOr<TrainSummary> summary = (*trainer)->Run(nullptr, {});
  EXPECT_TRUE(summary.ok()) << summary.status();
  return summary->last_checkpoint;
}

std::string ContentChecksumOf(const std::string& path) {
  absl::StatusOr<CheckpointSummary> summary = InspectCheckpoint(path);
  EXPECT_TRUE(summary.ok()) << path << ": " << summary.status();
  return summary.ok() ? summary->content_sha256 : "";
}

TEST(RepositoryPublishTest, TargetIsCheckedBeforeTraining) {
  const std::string root = Dir("checked");
  EXPECT_TRUE(ValidatePublishTarget("", "").ok());
  EXPECT_TRUE(ValidatePublishTarget(root, "mugl").ok());
  EXPECT_NE(ValidatePublishTarget(root, "").message().find("give both"),
            std::string::npos);
  EXPECT_NE(ValidatePublishTarget("", "mugl").message().find("give both"),
            std::string::npos);
  EXPECT_NE(ValidatePublishTarget(root, ".hidden").message().find("--model"),
            std::string::npos);
  EXPECT_NE(ValidatePublishTarget(root + "/absent", "mugl")
                .message()
                .find("--repository"),
            std::string::npos);
}

TEST(RepositoryPublishTest, EachPublishIsTheNextWholeVersion) {
  const std::string checkpoint = TinyRun(Dir("run"));
  const std::string root = Dir("repository");
  absl::StatusOr<int64_t> first =
      PublishCheckpointVersion(checkpoint, root, "mugl");
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_EQ(*first, 1);
  absl::StatusOr<int64_t> second =
      PublishCheckpointVersion(checkpoint, root, "mugl");
  ASSERT_TRUE(second.ok()) << second.status();
  EXPECT_EQ(*second, 2);

  absl::StatusOr<std::vector<RepositoryModel>> models =
      ScanModelRepository(root);
  ASSERT_TRUE(models.ok()) << models.status();
  ASSERT_EQ(models->size(), 1u);
  EXPECT_EQ((*models)[0].name, "mugl");
  ASSERT_EQ((*models)[0].versions.size(), 2u);
  for (const RepositoryVersion& version : (*models)[0].versions) {
    EXPECT_TRUE(version.problem.empty()) << version.problem;
    EXPECT_EQ(
        version.checkpoint_path,
        root + "/mugl/" + std::to_string(version.version) + "/model.mugl");
    EXPECT_EQ(ContentChecksumOf(version.checkpoint_path),
              ContentChecksumOf(checkpoint));
  }
  // A file that is not a checkpoint adds nothing.
  EXPECT_FALSE(
      PublishCheckpointVersion(root + "/none.mugl", root, "mugl").ok());
  EXPECT_EQ((*ScanModelRepository(root))[0].versions.size(), 2u);
}

TEST(RepositoryPublishTest, TheToolAddsItsFinalCheckpointAndSaysWhichVersion) {
  const std::string tool = std::string(MUGL_BINARY_DIR) + "/tools/mugl-train";
  const std::string root = Dir("tool-repository");
  const std::string out = Dir("tool-run");
  const std::string common = tool + " --data " + DataFile() +
                             " --epochs 1 --batch-size 8 --threads 1 "
                             "--seed 3 --save-every 0 --quiet --out-dir " +
                             out;
  std::string output;
  ASSERT_EQ(
      RunShell(common + " --repository " + root + " --model trained", &output),
      0)
      << output;
  EXPECT_NE(output.find("added as version 1 of model trained in " + root),
            std::string::npos)
      << output;
  const std::string version_file = root + "/trained/1/model.mugl";
  EXPECT_EQ(ContentChecksumOf(version_file),
            ContentChecksumOf(out + "/final.mugl"));

  // A bad model name stops the tool before it trains.
  const std::string other_out = Dir("tool-refused");
  output.clear();
  EXPECT_NE(
      RunShell(tool + " --data " + DataFile() + " --out-dir " + other_out +
                   " --repository " + root + " --model .bad --quiet",
               &output),
      0);
  EXPECT_NE(output.find("--model"), std::string::npos) << output;
  struct stat info;
  EXPECT_NE(stat((other_out + "/final.mugl").c_str(), &info), 0);
  EXPECT_NE(stat((other_out + "/train.jsonl").c_str(), &info), 0);
}

}  // namespace
}  // namespace mugl
