#include "server/model_registry.h"

#include <atomic>
#include <thread>
#include <vector>

#include "gtest/gtest.h"
#include "server/log.h"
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
  options.on_swap = [&](const LoadedModel& model) {
    ++swaps;
    EXPECT_EQ(model.model_version(), "reg-v1");
  };
  ModelRegistry registry(options, nullptr);
  EXPECT_EQ(registry.Current(), nullptr);
  absl::StatusOr<std::shared_ptr<const LoadedModel>> loaded =
      registry.Load(v1_);
  ASSERT_TRUE(loaded.ok()) << loaded.status();
  EXPECT_EQ(registry.Current(), *loaded);
  EXPECT_EQ((*loaded)->model_version(), "reg-v1");
  EXPECT_EQ((*loaded)->checkpoint_path, v1_);
  EXPECT_EQ((*loaded)->serial, 1u);
  EXPECT_EQ(swaps, 1);
}

TEST_F(ModelRegistryTest, SwapKeepsPinnedModelsAlive) {
  ModelRegistry registry({}, nullptr);
  ASSERT_TRUE(registry.Load(v1_).ok());
  std::shared_ptr<const LoadedModel> pinned = registry.Current();
  ASSERT_TRUE(registry.Load(v2_).ok());
  EXPECT_EQ(registry.Current()->model_version(), "reg-v2");
  EXPECT_EQ(registry.Current()->serial, 2u);
  // The old model still generates for whoever holds it.
  EXPECT_EQ(pinned->model_version(), "reg-v1");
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
  options.on_swap = [&](const LoadedModel&) {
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
