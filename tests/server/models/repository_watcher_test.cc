#include "server/models/repository_watcher.h"

#include <prometheus/text_serializer.h>

#include <filesystem>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "motion/model_repository_layout.h"
#include "server/ops/log.h"
#include "server/ops/metrics.h"
#include "tests/server/test_checkpoints.h"

namespace mugl::server {
namespace {

namespace fs = std::filesystem;
using mugl::testing::RandomCheckpointFile;
using mugl::testing::ReadFileBytes;
using mugl::testing::WriteFileBytes;

// What ListModels would say of one model: "version:state" in order, and the
// default version.
std::string Describe(const ModelRegistry& registry, const std::string& name) {
  for (const ModelStatusSnapshot& model : registry.Snapshot().models) {
    if (model.name != name) continue;
    std::string out;
    for (const VersionStatus& v : model.versions) {
      absl::StrAppend(&out, v.version, ":", VersionStateName(v.state), " ");
    }
    absl::StrAppend(&out, "default=", model.default_version);
    return out;
  }
  return "absent";
}

class RepositoryWatcherTest : public ::testing::Test {
 protected:
  void SetUp() override {
    SetLoggingEnabled(false);
    for (int i = 0; i < 3; ++i) {
      absl::StatusOr<std::string> path =
          RandomCheckpointFile(absl::StrCat("repo-v", i + 1), 40 + i);
      ASSERT_TRUE(path.ok()) << path.status();
      checkpoints_.push_back(*path);
    }
    root_ = mugl::testing::MakeTempDir();
  }
  void TearDown() override {
    fs::remove_all(root_);
    SetLoggingEnabled(true);
  }

  // Drops checkpoint `which` in as DIR/<model>/<version>/model.mugl, staged
  // and renamed as an operator would.
  void DropIn(const std::string& model, int64_t version, int which) {
    ASSERT_TRUE(
        mugl::testing::DropInVersion(root_, model, version, checkpoints_[which])
            .ok());
  }
  void Labels(const std::string& model,
              const std::map<std::string, int64_t>& labels) {
    ASSERT_TRUE(WriteLabelsFile(root_, model, labels).ok());
  }

  RepositoryWatcherOptions Options(int latest = 1) {
    RepositoryWatcherOptions options;
    options.root = root_;
    options.latest_versions = latest;
    options.poll_interval = absl::Milliseconds(50);
    return options;
  }

  std::vector<std::string> checkpoints_;
  std::string root_;
};

TEST_F(RepositoryWatcherTest, ServesTheLatestAndReplacesItOnlyOnceLoaded) {
  DropIn("m", 1, 0);
  DropIn("m", 2, 1);
  ModelRegistry registry({}, nullptr);
  RepositoryWatcher watcher(Options(), &registry);
  ASSERT_TRUE(watcher.PollNow().ok());
  EXPECT_EQ(Describe(registry, "m"), "2:available default=2");
  EXPECT_EQ((*registry.Resolve("", ""))->checkpoint_id(), "repo-v2");

  std::shared_ptr<const LoadedModel> pinned = *registry.Resolve("m", "2");
  DropIn("m", 3, 2);
  ASSERT_TRUE(watcher.PollNow().ok());
  // 2 is unloading while a call holds it; 3 serves.
  EXPECT_EQ(Describe(registry, "m"), "2:unloading 3:available default=3");
  EXPECT_EQ(registry.Resolve("m", "2").status().code(),
            absl::StatusCode::kNotFound);
  pinned.reset();
  ASSERT_TRUE(watcher.PollNow().ok());
  EXPECT_EQ(Describe(registry, "m"), "3:available default=3");
}

TEST_F(RepositoryWatcherTest, AForgottenVersionLeavesNoMetricSeries) {
  ServerMetrics metrics(64);
  DropIn("m", 1, 0);
  ModelRegistry registry({}, &metrics);
  RepositoryWatcher watcher(Options(), &registry);
  ASSERT_TRUE(watcher.PollNow().ok());
  metrics.RecordVersionCall("m", 1);
  auto scrape = [&] {
    return prometheus::TextSerializer().Serialize(
        metrics.registry()->Collect());
  };
  EXPECT_THAT(scrape(),
              ::testing::HasSubstr(
                  "mugl_model_calls_total{model=\"m\",version=\"1\"} 1"));
  EXPECT_THAT(scrape(), ::testing::HasSubstr("mugl_model_info{checksum="));
  DropIn("m", 2, 1);
  ASSERT_TRUE(watcher.PollNow().ok());
  const std::string after = scrape();
  EXPECT_THAT(after, ::testing::Not(::testing::HasSubstr("version=\"1\"")));
  EXPECT_THAT(after,
              ::testing::HasSubstr("mugl_model_version_state{model=\"m\",state="
                                   "\"available\",version=\"2\"} 1"));
}

TEST_F(RepositoryWatcherTest, ABrokenVersionIsRefusedUntilItsFileChanges) {
  ServerMetrics metrics(64);
  DropIn("m", 1, 0);
  ModelRegistry registry({}, &metrics);
  RepositoryWatcher watcher(Options(), &registry);
  ASSERT_TRUE(watcher.PollNow().ok());

  // A half-copied version: truncated file.
  const fs::path v2 = fs::path(root_) / "m" / "2";
  fs::create_directories(v2);
  std::string bytes = *ReadFileBytes(checkpoints_[1]);
  ASSERT_TRUE(
      WriteFileBytes((v2 / "model.mugl").string(), bytes.substr(0, 1000)).ok());
  ASSERT_TRUE(watcher.PollNow().ok());
  EXPECT_EQ(Describe(registry, "m"), "1:available 2:failed default=1");
  // Polled again unchanged: not retried (one failure counted).
  ASSERT_TRUE(watcher.PollNow().ok());
  const std::string scrape =
      prometheus::TextSerializer().Serialize(metrics.registry()->Collect());
  EXPECT_THAT(scrape,
              ::testing::HasSubstr("mugl_model_loads_total{model=\"m\",result="
                                   "\"failure\"} 1\n"));
  EXPECT_THAT(scrape,
              ::testing::HasSubstr("mugl_model_version_state{model=\"m\",state="
                                   "\"failed\",version=\"2\"} 1\n"));
  RegistrySnapshot snapshot = registry.Snapshot();
  EXPECT_THAT(snapshot.models[0].versions[1].error,
              ::testing::HasSubstr("model.mugl"));
  // The copy finishes: the new file is loaded, and 1 goes.
  ASSERT_TRUE(WriteFileBytes((v2 / "model.mugl").string(), bytes).ok());
  ASSERT_TRUE(watcher.PollNow().ok());
  EXPECT_EQ(Describe(registry, "m"), "2:available default=2");
}

TEST_F(RepositoryWatcherTest, AVersionDirectoryWithoutCheckpointIsFailed) {
  DropIn("m", 1, 0);
  fs::create_directories(fs::path(root_) / "m" / "2");
  ModelRegistry registry({}, nullptr);
  RepositoryWatcher watcher(Options(), &registry);
  ASSERT_TRUE(watcher.PollNow().ok());
  EXPECT_EQ(Describe(registry, "m"), "1:available 2:failed default=1");
  // Removed again: forgotten.
  fs::remove_all(fs::path(root_) / "m" / "2");
  ASSERT_TRUE(watcher.PollNow().ok());
  EXPECT_EQ(Describe(registry, "m"), "1:available default=1");
}

TEST_F(RepositoryWatcherTest, LabelsPinRollOutAndRollBack) {
  DropIn("m", 1, 0);
  Labels("m", {{"stable", 1}});
  ModelRegistry registry({}, nullptr);
  RepositoryWatcher watcher(Options(), &registry);
  ASSERT_TRUE(watcher.PollNow().ok());
  EXPECT_EQ(Describe(registry, "m"), "1:available default=1");

  // A canary: loaded (the latest), but unpinned calls stay on stable.
  DropIn("m", 2, 1);
  Labels("m", {{"stable", 1}, {"canary", 2}});
  ASSERT_TRUE(watcher.PollNow().ok());
  EXPECT_EQ(Describe(registry, "m"), "1:available 2:available default=1");
  EXPECT_EQ((*registry.Resolve("m", "canary"))->version, 2);

  // Roll out: stable -> 2; 1 is neither latest nor labelled and goes.
  Labels("m", {{"stable", 2}});
  ASSERT_TRUE(watcher.PollNow().ok());
  EXPECT_EQ(Describe(registry, "m"), "2:available default=2");

  // Roll back: stable -> 1, which is loaded again and takes over; 2 stays
  // as the latest version.
  Labels("m", {{"stable", 1}});
  ASSERT_TRUE(watcher.PollNow().ok());
  EXPECT_EQ(Describe(registry, "m"), "1:available 2:available default=1");

  // A malformed labels file keeps the labels as they were.
  ASSERT_TRUE(WriteFileBytes(root_ + "/m/labels", "stable\n").ok());
  ASSERT_TRUE(watcher.PollNow().ok());
  EXPECT_EQ(Describe(registry, "m"), "1:available 2:available default=1");
}

TEST_F(RepositoryWatcherTest, ALabelMovesOnlyOnceItsVersionLoaded) {
  DropIn("m", 1, 0);
  Labels("m", {{"stable", 1}});
  ModelRegistry registry({}, nullptr);
  RepositoryWatcher watcher(Options(), &registry);
  ASSERT_TRUE(watcher.PollNow().ok());
  // stable -> 2, but 2 is broken: stable stays on 1, which keeps serving.
  const fs::path v2 = fs::path(root_) / "m" / "2";
  fs::create_directories(v2);
  ASSERT_TRUE(WriteFileBytes((v2 / "model.mugl").string(), "garbage").ok());
  Labels("m", {{"stable", 2}});
  ASSERT_TRUE(watcher.PollNow().ok());
  EXPECT_EQ(Describe(registry, "m"), "1:available 2:failed default=1");
  EXPECT_EQ(registry.Snapshot().models[0].pending_labels,
            (std::map<std::string, int64_t>{{"stable", 2}}));
}

TEST_F(RepositoryWatcherTest, RemovedVersionsAndModelsAreUnloaded) {
  DropIn("a", 1, 0);
  DropIn("a", 2, 1);
  DropIn("b", 1, 2);
  ModelRegistry registry({}, nullptr);
  RepositoryWatcher watcher(Options(2), &registry);
  ASSERT_TRUE(watcher.PollNow().ok());
  EXPECT_EQ(Describe(registry, "a"), "1:available 2:available default=2");
  EXPECT_EQ(Describe(registry, "b"), "1:available default=1");
  EXPECT_EQ(registry.Snapshot().default_model, "");  // two models

  fs::remove_all(fs::path(root_) / "a" / "2");
  fs::remove_all(fs::path(root_) / "b");
  ASSERT_TRUE(watcher.PollNow().ok());
  EXPECT_EQ(Describe(registry, "a"), "1:available default=1");
  EXPECT_EQ(Describe(registry, "b"), "absent");
  EXPECT_EQ(registry.Snapshot().default_model, "a");
}

TEST_F(RepositoryWatcherTest, AnUnreadableRepositoryUnloadsNothing) {
  DropIn("m", 1, 0);
  ModelRegistry registry({}, nullptr);
  RepositoryWatcherOptions options = Options();
  const std::string moved = root_ + ".away";
  RepositoryWatcher watcher(options, &registry);
  ASSERT_TRUE(watcher.PollNow().ok());
  fs::rename(root_, moved);
  EXPECT_EQ(watcher.PollNow().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(Describe(registry, "m"), "1:available default=1");
  fs::rename(moved, root_);
}

TEST_F(RepositoryWatcherTest, TheThreadPollsAtItsInterval) {
  DropIn("m", 1, 0);
  ModelRegistry registry({}, nullptr);
  RepositoryWatcher watcher(Options(), &registry);
  ASSERT_TRUE(watcher.PollNow().ok());
  watcher.Start();
  DropIn("m", 2, 1);
  const absl::Time deadline = absl::Now() + absl::Seconds(30);
  while (Describe(registry, "m") != "2:available default=2" &&
         absl::Now() < deadline) {
    absl::SleepFor(absl::Milliseconds(20));
  }
  EXPECT_EQ(Describe(registry, "m"), "2:available default=2");
  watcher.Stop();
}

}  // namespace
}  // namespace mugl::server
