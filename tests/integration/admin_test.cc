// ModelAdmin against a real server on 127.0.0.1:0: a checkpoint swap while
// clients keep generating, failed swaps that leave the old model serving,
// bearer-token checks and the checkpoint directory policy.
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <set>
#include <thread>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/clock.h"
#include "gtest/gtest.h"
#include "model/generator.h"
#include "server/ops/log.h"
#include "tests/integration/integration_support.h"
#include "tests/server/test_checkpoints.h"

namespace mugl::testing {
namespace {

class AdminTest : public ::testing::Test {
 protected:
  void SetUp() override {
    absl::StatusOr<std::string> v1 = RandomCheckpointFile("swap-v1", 41);
    absl::StatusOr<std::string> v2 = RandomCheckpointFile("swap-v2", 42);
    ASSERT_TRUE(v1.ok() && v2.ok());
    v1_ = *v1;
    v2_ = *v2;
    dir_ = MakeTempDir();
  }

  void Start(server::ServerOptions options) {
    server_ = StartServer(std::move(options));
    ASSERT_NE(server_, nullptr);
    stub_ = v1::MotionGenerator::NewStub(Connect(server_->port()));
    admin_ = v1::ModelAdmin::NewStub(Connect(server_->admin_port()));
  }

  std::string ServingVersion() {
    grpc::ClientContext context;
    v1::ModelInfo info;
    grpc::Status status =
        stub_->GetModelInfo(&context, v1::GetModelInfoRequest(), &info);
    return status.ok() ? info.model_version() : status.error_message();
  }

  // A copy of v1 at dir_/name, changed by `edit`.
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
  std::unique_ptr<server::MuglServer> server_;
  std::unique_ptr<v1::MotionGenerator::Stub> stub_;
  std::unique_ptr<v1::ModelAdmin::Stub> admin_;
};

TEST_F(AdminTest, SwapWhileClientsGenerateFailsNoCallAndSeesBothVersions) {
  ASSERT_NO_FATAL_FAILURE(Start(TestServerOptions(v1_)));
  absl::StatusOr<std::unique_ptr<Generator>> reference_v1 =
      Generator::Load(v1_);
  absl::StatusOr<std::unique_ptr<Generator>> reference_v2 =
      Generator::Load(v2_);
  ASSERT_TRUE(reference_v1.ok() && reference_v2.ok());

  constexpr int kClients = 8;
  std::atomic<bool> swapped{false};
  std::atomic<int> calls{0};
  absl::Mutex mu;
  std::vector<std::string> failures;
  std::set<std::string> versions_seen;
  std::vector<int> calls_after_swap_seen_v2(kClients, 0);
  std::vector<std::thread> clients;
  const absl::Time give_up = absl::Now() + absl::Seconds(60);
  for (int c = 0; c < kClients; ++c) {
    clients.emplace_back([&, c] {
      // Each client: until it has seen v2 twice after the swap, bounded by
      // 400 calls and 60 seconds.
      for (int i = 0; i < 400 && absl::Now() < give_up; ++i) {
        const uint64_t seed = 1000 * c + i + 1;
        StreamResult result =
            Generate(*stub_, MakeRequest((c * 13 + i) % 120, 3, seed));
        ++calls;
        absl::MutexLock lock(&mu);
        if (!result.status.ok() || result.motions.size() != 3) {
          failures.push_back(result.status.error_message());
          continue;
        }
        const std::string version = result.motions[0].model_version();
        versions_seen.insert(version);
        for (const v1::Motion& m : result.motions) {
          if (m.model_version() != version) failures.push_back("mixed call");
        }
        // Every motion is its version's.
        const Generator& reference =
            version == "swap-v1" ? **reference_v1 : **reference_v2;
        OutputOptions output;
        output.include_rotations = false;
        absl::StatusOr<std::vector<Motion>> expected =
            reference.GenerateRequest((c * 13 + i) % 120, seed, 1, 0, output);
        if (expected.ok()) {
          SCOPED_TRACE(absl::StrCat(version, " class ", (c * 13 + i) % 120,
                                    " seed ", seed));
          ExpectMotionEquals(result.motions[0], (*expected)[0],
                             kRandomNetworkTolerance);
        }
        if (swapped && version == "swap-v2" &&
            ++calls_after_swap_seen_v2[c] >= 2) {
          return;
        }
      }
    });
  }
  // Let the clients get going on v1, then swap.
  while (calls < 3 * kClients && absl::Now() < give_up) {
    absl::SleepFor(absl::Milliseconds(5));
  }
  v1::ModelInfo info;
  grpc::Status load = LoadCheckpoint(*admin_, v2_, "", &info);
  swapped = true;
  for (std::thread& t : clients) t.join();

  ASSERT_TRUE(load.ok()) << load.error_message();
  EXPECT_EQ(info.model_version(), "swap-v2");
  EXPECT_TRUE(failures.empty())
      << failures.size()
      << " failed, first: " << (failures.empty() ? "" : failures[0]);
  EXPECT_EQ(versions_seen, (std::set<std::string>{"swap-v1", "swap-v2"}));
  for (int c = 0; c < kClients; ++c) {
    EXPECT_GE(calls_after_swap_seen_v2[c], 2) << "client " << c;
  }
  EXPECT_EQ(ServingVersion(), "swap-v2");
}

TEST_F(AdminTest, FailedSwapsLeaveTheOldModelServing) {
  ASSERT_NO_FATAL_FAILURE(Start(TestServerOptions(v1_)));
  struct Case {
    std::string path;
    grpc::StatusCode code;
  };
  const std::vector<Case> cases = {
      {dir_ + "/missing.mugl", grpc::StatusCode::FAILED_PRECONDITION},
      {Damaged("corrupt.mugl",
               [](std::string* b) { (*b)[b->size() / 2] ^= 0x01; }),
       grpc::StatusCode::FAILED_PRECONDITION},
      {Damaged("truncated.mugl", [](std::string* b) { b->resize(1000); }),
       grpc::StatusCode::FAILED_PRECONDITION},
      {Damaged("not-a-checkpoint.mugl",
               [](std::string* b) { *b = "hello, world\n"; }),
       grpc::StatusCode::INVALID_ARGUMENT},
      {"", grpc::StatusCode::INVALID_ARGUMENT},
  };
  for (const Case& c : cases) {
    grpc::Status status = LoadCheckpoint(*admin_, c.path);
    EXPECT_EQ(status.error_code(), c.code)
        << c.path << ": " << status.error_message();
    EXPECT_FALSE(status.error_message().empty());
    EXPECT_EQ(ServingVersion(), "swap-v1");
    StreamResult result = Generate(*stub_, MakeRequest(1, 2, 3));
    EXPECT_TRUE(result.status.ok());
    ASSERT_EQ(result.motions.size(), 2u);
    EXPECT_EQ(result.motions[0].model_version(), "swap-v1");
  }
}

grpc::Status AdminGetModelInfo(v1::ModelAdmin::Stub& stub,
                               const std::string& authorization) {
  grpc::ClientContext context;
  if (!authorization.empty()) {
    context.AddMetadata("authorization", authorization);
  }
  v1::ModelInfo info;
  return stub.GetModelInfo(&context, v1::GetModelInfoRequest(), &info);
}

TEST_F(AdminTest, BearerTokenIsRequiredWhenConfigured) {
  server::ServerOptions options = TestServerOptions(v1_);
  options.admin_token = "correct-horse";
  ASSERT_NO_FATAL_FAILURE(Start(options));
  for (const std::string& bad :
       {std::string(), std::string("Bearer wrong"),
        std::string("Bearer correct-hors"), std::string("Basic correct-horse"),
        std::string("correct-horse")}) {
    EXPECT_EQ(AdminGetModelInfo(*admin_, bad).error_code(),
              grpc::StatusCode::UNAUTHENTICATED)
        << bad;
  }
  EXPECT_TRUE(AdminGetModelInfo(*admin_, "Bearer correct-horse").ok());
  EXPECT_EQ(LoadCheckpoint(*admin_, v2_, "").error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(LoadCheckpoint(*admin_, v2_, "wrong").error_code(),
            grpc::StatusCode::UNAUTHENTICATED);
  EXPECT_EQ(ServingVersion(), "swap-v1");
  // Refused before any load was tried: the registry saw nothing (the only
  // load so far is the one at start).
  absl::StatusOr<std::string> scrape =
      HttpGet(server_->metrics_port(), "/metrics");
  ASSERT_TRUE(scrape.ok()) << scrape.status();
  EXPECT_LE(
      SampleValue(*scrape, "mugl_model_loads_total", {"result=\"failure\""}),
      0);
  EXPECT_EQ(
      SampleValue(*scrape, "mugl_model_loads_total", {"result=\"success\""}),
      1);
  EXPECT_TRUE(LoadCheckpoint(*admin_, v2_, "correct-horse").ok());
  EXPECT_EQ(ServingVersion(), "swap-v2");
}

TEST_F(AdminTest, NoTokenConfiguredMeansOpenAdmin) {
  ASSERT_NO_FATAL_FAILURE(Start(TestServerOptions(v1_)));
  EXPECT_TRUE(AdminGetModelInfo(*admin_, "").ok());
}

TEST_F(AdminTest, CheckpointDirRefusesPathsOutsideIt) {
  const std::string models = dir_ + "/models";
  ASSERT_EQ(::mkdir(models.c_str(), 0755), 0);
  absl::StatusOr<std::string> bytes = ReadFileBytes(v2_);
  ASSERT_TRUE(bytes.ok());
  ASSERT_TRUE(WriteFileBytes(models + "/v2.mugl", *bytes).ok());
  ASSERT_EQ(::symlink(v2_.c_str(), (models + "/link-out.mugl").c_str()), 0);
  server::ServerOptions options = TestServerOptions(v1_);  // start: any path
  options.checkpoint_dir = models;
  ASSERT_NO_FATAL_FAILURE(Start(options));

  EXPECT_EQ(LoadCheckpoint(*admin_, v2_).error_code(),
            grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_EQ(LoadCheckpoint(*admin_, "../../../../etc/passwd").error_code(),
            grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_EQ(LoadCheckpoint(*admin_, "link-out.mugl").error_code(),
            grpc::StatusCode::PERMISSION_DENIED);
  EXPECT_EQ(LoadCheckpoint(*admin_, "missing.mugl").error_code(),
            grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_EQ(ServingVersion(), "swap-v1");
  v1::ModelInfo info;
  grpc::Status status = LoadCheckpoint(*admin_, "v2.mugl", "", &info);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(info.model_version(), "swap-v2");
  EXPECT_EQ(info.checkpoint_path(), models + "/v2.mugl");
  EXPECT_EQ(ServingVersion(), "swap-v2");
}

TEST_F(AdminTest, AdminIsNotOnTheMainPort) {
  ASSERT_NO_FATAL_FAILURE(Start(TestServerOptions(v1_)));
  auto wrong = v1::ModelAdmin::NewStub(Connect(server_->port()));
  EXPECT_EQ(LoadCheckpoint(*wrong, v2_).error_code(),
            grpc::StatusCode::UNIMPLEMENTED);
  EXPECT_EQ(ServingVersion(), "swap-v1");
}

}  // namespace
}  // namespace mugl::testing
