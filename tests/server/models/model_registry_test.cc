#include "server/models/model_registry.h"

#include <atomic>
#include <thread>
#include <vector>

#include "gtest/gtest.h"
#include "server/ops/log.h"
#include "tests/server/test_checkpoints.h"
#include "tests/server/test_models.h"

namespace mugl::server {
namespace {

using mugl::testing::RandomCheckpointFile;
using mugl::testing::ReadFileBytes;
using mugl::testing::WriteFileBytes;

class ModelRegistryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    absl::StatusOr<std::string> v1 = RandomCheckpointFile("reg-v1", 21);
    absl::StatusOr<std::string> v2 = RandomCheckpointFile("reg-v2", 22);
    ASSERT_TRUE(v1.ok() && v2.ok());
    v1_ = *v1;
    v2_ = *v2;
    dir_ = mugl::testing::MakeTempDir();
    SetLoggingEnabled(false);
  }
  void TearDown() override { SetLoggingEnabled(true); }

  // A copy of v1 changed by `edit`.
  std::string Damaged(const std::string& name,
                      void (*edit)(std::string* bytes)) {
    absl::StatusOr<std::string> bytes = ReadFileBytes(v1_);
    EXPECT_TRUE(bytes.ok());
    edit(&*bytes);
    const std::string path = dir_ + "/" + name;
    EXPECT_TRUE(WriteFileBytes(path, *bytes).ok());
    return path;
  }

  std::string v1_, v2_, dir_;
};

TEST_F(ModelRegistryTest, EmptyUntilLoadedThenServesTheCheckpoint) {
  int swaps = 0;
  ModelRegistryOptions options;
  options.on_available = [&](const LoadedModel& model) {
    ++swaps;
    EXPECT_EQ(model.checkpoint_id(), "reg-v1");
  };
  ModelRegistry registry(options, nullptr);
  EXPECT_EQ(registry.Current(), nullptr);
  absl::StatusOr<std::shared_ptr<const LoadedModel>> loaded =
      registry.Load(v1_);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(registry.Current(), *loaded);
  EXPECT_EQ((*loaded)->checkpoint_id(), "reg-v1");
  EXPECT_EQ((*loaded)->checkpoint_path, v1_);
  EXPECT_EQ((*loaded)->serial, 1u);
  EXPECT_EQ(swaps, 1);
}

TEST_F(ModelRegistryTest, SwapKeepsPinnedModelsAlive) {
  ModelRegistry registry({}, nullptr);
  ASSERT_TRUE(registry.Load(v1_).ok());
  std::shared_ptr<const LoadedModel> pinned = registry.Current();
  ASSERT_TRUE(registry.Load(v2_).ok());
  EXPECT_EQ(registry.Current()->checkpoint_id(), "reg-v2");
  EXPECT_EQ(registry.Current()->serial, 2u);
  // The old model still generates for whoever holds it.
  EXPECT_EQ(pinned->checkpoint_id(), "reg-v1");
  absl::StatusOr<std::vector<Motion>> motions =
      pinned->generator->GenerateRequest(0, 1, 2, 0, {});
  ASSERT_TRUE(motions.ok()) << motions.status();
  EXPECT_EQ(motions->size(), 2u);
  std::weak_ptr<const LoadedModel> weak = pinned;
  pinned.reset();
  EXPECT_TRUE(weak.expired());  // the registry let go of it
}

TEST_F(ModelRegistryTest, FailedLoadsLeaveTheOldModelServing) {
  ServerMetrics metrics(64);
  ModelRegistry registry({}, &metrics);
  ASSERT_TRUE(registry.Load(v1_).ok());
  const std::shared_ptr<const LoadedModel> before = registry.Current();

  struct Case {
    std::string path;
    absl::StatusCode code;
  };
  const std::vector<Case> cases = {
      {dir_ + "/missing.mugl", absl::StatusCode::kFailedPrecondition},
      {Damaged("corrupt.mugl",
               [](std::string* b) { (*b)[b->size() / 2] ^= 0x5a; }),
       absl::StatusCode::kFailedPrecondition},
      {Damaged("truncated.mugl",
               [](std::string* b) { b->resize(b->size() / 3); }),
       absl::StatusCode::kFailedPrecondition},
      {Damaged("garbage.mugl",
               [](std::string* b) { *b = std::string(4096, 'g'); }),
       absl::StatusCode::kInvalidArgument},
      {dir_, absl::StatusCode::kInvalidArgument},  // a directory
  };
  for (const Case& c : cases) {
    absl::StatusOr<std::shared_ptr<const LoadedModel>> result =
        registry.Load(c.path);
    ASSERT_FALSE(result.ok()) << c.path;
    EXPECT_EQ(result.status().code(), c.code) << result.status();
    EXPECT_NE(result.status().message().find(c.path), absl::string_view::npos)
        << result.status();
    EXPECT_EQ(registry.Current(), before);
  }
}

TEST_F(ModelRegistryTest, MapLoadErrorCodes) {
  EXPECT_EQ(MapLoadError(absl::NotFoundError("x"), "p").code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(MapLoadError(absl::DataLossError("x"), "p").code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(MapLoadError(absl::InvalidArgumentError("x"), "p").code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(MapLoadError(absl::FailedPreconditionError("x"), "p").code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ(
      MapLoadError(absl::InvalidArgumentError("bad magic"), "f.mugl").message(),
      "checkpoint \"f.mugl\": bad magic");
}

TEST_F(ModelRegistryTest, ConcurrentLoadsAreSerialised) {
  std::atomic<int> in_swap{0};
  std::atomic<bool> overlapped{false};
  ModelRegistryOptions options;
  options.on_available = [&](const LoadedModel&) {
    if (in_swap.fetch_add(1) != 0) overlapped = true;
    absl::SleepFor(absl::Milliseconds(20));
    in_swap.fetch_sub(1);
  };
  ModelRegistry registry(options, nullptr);
  std::vector<std::thread> threads;
  std::atomic<int> ok{0};
  for (int i = 0; i < 4; ++i) {
    threads.emplace_back([&, i] {
      if (registry.Load(i % 2 == 0 ? v1_ : v2_).ok()) ++ok;
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(ok, 4);
  EXPECT_FALSE(overlapped);
  EXPECT_EQ(registry.Current()->serial, 4u);
}

}  // namespace
}  // namespace mugl::server

namespace mugl::server {
namespace {

class ModelVersionsTest : public ModelRegistryTest {};

TEST_F(ModelVersionsTest, LoadIsVersionOneOfTheDefaultModelThenTwo) {
  ModelRegistry registry({}, nullptr);
  absl::StatusOr<std::shared_ptr<const LoadedModel>> first = registry.Load(v1_);
  ASSERT_TRUE(first.ok()) << first.status();
  EXPECT_EQ((*first)->name, kDefaultModelName);
  EXPECT_EQ((*first)->version, 1);
  absl::StatusOr<std::shared_ptr<const LoadedModel>> second =
      registry.Load(v2_);
  ASSERT_TRUE(second.ok());
  EXPECT_EQ((*second)->version, 2);
  // The latest one version is kept: 1 is unloading while `first` holds it.
  RegistrySnapshot snapshot = registry.Snapshot();
  ASSERT_EQ(snapshot.models.size(), 1u);
  EXPECT_EQ(snapshot.default_model, kDefaultModelName);
  ASSERT_EQ(snapshot.models[0].versions.size(), 2u);
  EXPECT_EQ(snapshot.models[0].versions[0].state, VersionState::kUnloading);
  EXPECT_EQ(snapshot.models[0].versions[1].state, VersionState::kAvailable);
  EXPECT_EQ(snapshot.models[0].default_version, 2);
  EXPECT_EQ(registry.Resolve("", "1").status().code(),
            absl::StatusCode::kNotFound);
  EXPECT_EQ(registry.ReleaseUnloaded(), 0);  // still held
  first->reset();
  EXPECT_EQ(registry.ReleaseUnloaded(), 1);
  EXPECT_EQ(registry.Snapshot().models[0].versions.size(), 1u);
}

TEST_F(ModelVersionsTest, KeepsTheLatestNVersions) {
  ModelRegistryOptions options;
  options.latest_versions = 2;
  ModelRegistry registry(options, nullptr);
  ASSERT_TRUE(registry.LoadNextVersion("m", v1_).ok());
  ASSERT_TRUE(registry.LoadNextVersion("m", v2_).ok());
  ASSERT_TRUE(registry.LoadNextVersion("m", v1_).ok());
  EXPECT_FALSE(registry.Resolve("m", "1").ok());
  EXPECT_EQ((*registry.Resolve("m", "2"))->checkpoint_id(), "reg-v2");
  EXPECT_EQ((*registry.Resolve("m", "3"))->checkpoint_id(), "reg-v1");
  EXPECT_EQ((*registry.Resolve("m", ""))->version, 3);
  // The only model is the default one.
  EXPECT_EQ((*registry.Resolve("", ""))->version, 3);
}

TEST_F(ModelVersionsTest, SelectorsPinExactlyOrSayWhatIsAvailable) {
  ModelRegistry registry({}, nullptr);
  EXPECT_EQ(registry.Resolve("", "").status().code(),
            absl::StatusCode::kUnavailable);
  ASSERT_TRUE(registry.LoadVersion("m", 3, v1_, {}).ok());
  ASSERT_TRUE(registry.LoadVersion("m", 5, v2_, {}).ok());
  ASSERT_TRUE(registry.LoadVersion("other", 1, v2_, {}).ok());
  EXPECT_EQ((*registry.Resolve("m", "3"))->version, 3);
  EXPECT_EQ((*registry.Resolve("m", ""))->version, 5);  // the latest

  absl::Status missing = registry.Resolve("m", "4").status();
  EXPECT_EQ(missing.code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(missing.message(),
            "model_version: version 4 is not available; model \"m\" has "
            "available versions: 3, 5; labels: none");
  absl::Status label = registry.Resolve("m", "canary").status();
  EXPECT_EQ(label.code(), absl::StatusCode::kNotFound);
  EXPECT_NE(label.message().find("no label \"canary\""), std::string::npos);
  absl::Status model = registry.Resolve("nope", "").status();
  EXPECT_EQ(model.code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(model.message(),
            "model: \"nope\" is not served; models: \"m\", \"other\"");
  EXPECT_EQ(registry.Resolve("m", "03").status().code(),
            absl::StatusCode::kInvalidArgument);
  // Two models and no default: a request must name one.
  absl::Status unnamed = registry.Resolve("", "").status();
  EXPECT_EQ(unnamed.code(), absl::StatusCode::kNotFound);
  EXPECT_NE(unnamed.message().find("name one of: m, other"), std::string::npos);
}

TEST_F(ModelVersionsTest, DefaultModelOption) {
  ModelRegistryOptions options;
  options.default_model = "other";
  ModelRegistry registry(options, nullptr);
  ASSERT_TRUE(registry.LoadVersion("m", 1, v1_, {}).ok());
  ASSERT_TRUE(registry.LoadVersion("other", 1, v2_, {}).ok());
  EXPECT_EQ((*registry.Resolve("", ""))->name, "other");
  EXPECT_EQ(registry.Snapshot().default_model, "other");
}

TEST_F(ModelVersionsTest, LabelsMoveOnlyToAvailableVersions) {
  ModelRegistry registry({}, nullptr);
  ASSERT_TRUE(registry.LoadVersion("m", 1, v1_, {}).ok());
  registry.SetWantedLabels("m", {{"stable", 1}});
  ASSERT_TRUE(registry.LoadVersion("m", 2, v2_, {}).ok());
  // stable wins over the latest for requests without a version.
  EXPECT_EQ((*registry.Resolve("m", ""))->version, 1);
  EXPECT_EQ((*registry.Resolve("m", "stable"))->version, 1);

  // The label file moves stable to 3, which is not loaded: it stays on 1,
  // and is reported as pending.
  registry.SetWantedLabels("m", {{"stable", 3}, {"canary", 2}});
  EXPECT_EQ((*registry.Resolve("m", "stable"))->version, 1);
  EXPECT_EQ((*registry.Resolve("m", "canary"))->version, 2);
  ModelStatusSnapshot model = registry.Snapshot().models[0];
  EXPECT_EQ(model.labels,
            (std::map<std::string, int64_t>{{"canary", 2}, {"stable", 1}}));
  EXPECT_EQ(model.pending_labels,
            (std::map<std::string, int64_t>{{"stable", 3}}));
  EXPECT_EQ(model.versions[0].labels, std::vector<std::string>{"stable"});

  // 3 fails: stable still names 1.
  const std::string corrupt = Damaged(
      "corrupt.mugl", [](std::string* b) { (*b)[b->size() / 2] ^= 0x5a; });
  EXPECT_FALSE(registry.LoadVersion("m", 3, corrupt, {}).ok());
  EXPECT_EQ((*registry.Resolve("m", ""))->version, 1);
  EXPECT_EQ(registry.Snapshot().models[0].versions[2].state,
            VersionState::kFailed);
  EXPECT_EQ(registry.Snapshot().models[0].versions[2].error_code,
            absl::StatusCode::kFailedPrecondition);
  // Once 3 loads, stable moves to it.
  ASSERT_TRUE(registry.LoadVersion("m", 3, v1_, {}).ok());
  EXPECT_EQ((*registry.Resolve("m", ""))->version, 3);
  EXPECT_TRUE(registry.Snapshot().models[0].pending_labels.empty());

  // Unloading a labelled version drops its labels.
  registry.UnloadVersion("m", 2);
  EXPECT_EQ(registry.Resolve("m", "canary").status().code(),
            absl::StatusCode::kNotFound);
  // A label no longer in the file is dropped.
  registry.SetWantedLabels("m", {});
  EXPECT_EQ(registry.Resolve("m", "stable").status().code(),
            absl::StatusCode::kNotFound);
}

TEST_F(ModelVersionsTest, AnAvailableVersionIsNotLoadedTwice) {
  ModelRegistry registry({}, nullptr);
  ASSERT_TRUE(registry.LoadVersion("m", 1, v1_, {}).ok());
  EXPECT_EQ(registry.LoadVersion("m", 1, v2_, {}).status().code(),
            absl::StatusCode::kFailedPrecondition);
  EXPECT_EQ((*registry.Resolve("m", "1"))->checkpoint_id(), "reg-v1");
}

TEST_F(ModelVersionsTest, MarkFailedIsReportedOnce) {
  ServerMetrics metrics(64);
  ModelRegistry registry({}, &metrics);
  registry.MarkFailed("m", 1, "no *.mugl checkpoint in d", {});
  registry.MarkFailed("m", 1, "no *.mugl checkpoint in d", {});
  ModelStatusSnapshot model = registry.Snapshot().models[0];
  EXPECT_EQ(model.versions[0].state, VersionState::kFailed);
  EXPECT_EQ(model.versions[0].error, "no *.mugl checkpoint in d");
  registry.ForgetFailedVersion("m", 1);
  EXPECT_EQ(registry.ReleaseUnloaded(), 0);
  EXPECT_TRUE(registry.Snapshot().models.empty());
}

}  // namespace
}  // namespace mugl::server
