// A real server on 127.0.0.1 port 0 serving a model repository: pinned and
// unpinned calls over gRPC and HTTP, ListModels, the selectors of
// ListActions and GetModelInfo, LoadCheckpoint writing into the repository,
// per-version metrics; and the mugl-server binary's resident memory over 20
// load/unload cycles.
#include <httplib.h>

#include <filesystem>
#include <string>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "motion/model_repository_layout.h"
#include "server/server.h"
#include "tests/integration/integration_support.h"
#include "tests/integration/server_process.h"
#include "tests/server/test_checkpoints.h"

namespace mugl::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

class ModelRepositoryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    for (int i = 0; i < 3; ++i) {
      absl::StatusOr<std::string> path =
          RandomCheckpointFile(absl::StrCat("it-repo-v", i + 1), 50 + i);
      ASSERT_TRUE(path.ok()) << path.status();
      checkpoints_.push_back(*path);
    }
    root_ = MakeTempDir();
  }
  void TearDown() override {
    server_.reset();
    fs::remove_all(root_);
  }

  void DropIn(const std::string& model, int64_t version, int which) {
    ASSERT_TRUE(
        mugl::testing::DropInVersion(root_, model, version, checkpoints_[which])
            .ok());
  }

  void Start() {
    server::ServerOptions options = TestServerOptions("");
    options.model_repository = root_;
    options.model_repository_poll_interval = absl::Milliseconds(100);
    options.http_address = "127.0.0.1:0";
    server_ = StartServer(options);
    ASSERT_NE(server_, nullptr);
    stub_ = v1::MotionGenerator::NewStub(Connect(server_->port()));
    admin_ = v1::ModelAdmin::NewStub(Connect(server_->admin_port()));
  }

  v1::GenerateRequest Request(const std::string& model,
                              const std::string& version) {
    v1::GenerateRequest request = MakeRequest(3, 2, 77);
    request.set_model(model);
    request.set_model_version(version);
    return request;
  }

  v1::ListModelsResponse ListModels() {
    grpc::ClientContext context;
    v1::ListModelsResponse response;
    EXPECT_TRUE(
        stub_->ListModels(&context, v1::ListModelsRequest(), &response).ok());
    return response;
  }

  std::vector<std::string> checkpoints_;
  std::string root_;
  std::unique_ptr<server::MuglServer> server_;
  std::unique_ptr<v1::MotionGenerator::Stub> stub_;
  std::unique_ptr<v1::ModelAdmin::Stub> admin_;
};

TEST_F(ModelRepositoryTest, PinnedAndUnpinnedCalls) {
  DropIn("mugl", 1, 0);
  DropIn("mugl", 2, 1);
  DropIn("tuned", 1, 2);
  ASSERT_TRUE(WriteLabelsFile(root_, "mugl", {{"stable", 1}}).ok());
  ASSERT_NO_FATAL_FAILURE(Start());
  // Default model "mugl"? There are two models and no --default_model: an
  // old client, naming none, is told to name one.
  StreamResult unnamed = Generate(*stub_, MakeRequest(3, 1, 5));
  EXPECT_EQ(unnamed.status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_THAT(unnamed.status.error_message(), HasSubstr("mugl, tuned"));

  // Unpinned: the stable label's version; pinned: exactly that version.
  StreamResult stable = Generate(*stub_, Request("mugl", ""));
  ASSERT_TRUE(stable.status.ok()) << stable.status.error_message();
  ASSERT_EQ(stable.motions.size(), 2u);
  for (const v1::Motion& motion : stable.motions) {
    EXPECT_EQ(motion.model(), "mugl");
    EXPECT_EQ(motion.version(), 1);
    EXPECT_EQ(motion.model_version(), "it-repo-v1");
  }
  StreamResult two = Generate(*stub_, Request("mugl", "2"));
  ASSERT_TRUE(two.status.ok());
  EXPECT_EQ(two.motions[0].version(), 2);
  EXPECT_EQ(two.motions[0].model_version(), "it-repo-v2");
  StreamResult label = Generate(*stub_, Request("mugl", "stable"));
  ASSERT_TRUE(label.status.ok());
  EXPECT_EQ(label.motions[0].version(), 1);
  // The same (model, version, seed) gives the same motions.
  EXPECT_EQ(label.motions[1].SerializeAsString(),
            stable.motions[1].SerializeAsString());
  StreamResult tuned = Generate(*stub_, Request("tuned", ""));
  ASSERT_TRUE(tuned.status.ok());
  EXPECT_EQ(tuned.motions[0].model(), "tuned");
  EXPECT_EQ(tuned.motions[0].model_version(), "it-repo-v3");

  StreamResult missing = Generate(*stub_, Request("mugl", "9"));
  EXPECT_EQ(missing.status.error_code(), grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(missing.status.error_message(),
            "model_version: version 9 is not available; model \"mugl\" has "
            "available versions: 1, 2; labels: stable=1");
  EXPECT_TRUE(missing.motions.empty());
  StreamResult unknown = Generate(*stub_, Request("nope", ""));
  EXPECT_EQ(unknown.status.error_code(), grpc::StatusCode::NOT_FOUND);
  StreamResult long_name = Generate(*stub_, Request(std::string(200, 'm'), ""));
  EXPECT_EQ(long_name.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);

  // ListActions and GetModelInfo take the same selectors.
  grpc::ClientContext info_context;
  v1::GetModelInfoRequest info_request;
  info_request.set_model("mugl");
  info_request.set_model_version("stable");
  v1::ModelInfo info;
  ASSERT_TRUE(stub_->GetModelInfo(&info_context, info_request, &info).ok());
  EXPECT_EQ(info.model(), "mugl");
  EXPECT_EQ(info.version(), 1);
  EXPECT_EQ(info.model_version(), "it-repo-v1");
  EXPECT_THAT(info.labels(), ::testing::ElementsAre("stable"));
  grpc::ClientContext actions_context;
  v1::ListActionsRequest actions_request;
  actions_request.set_model("mugl");
  actions_request.set_model_version("7");
  v1::ListActionsResponse actions;
  EXPECT_EQ(stub_->ListActions(&actions_context, actions_request, &actions)
                .error_code(),
            grpc::StatusCode::NOT_FOUND);

  const v1::ListModelsResponse models = ListModels();
  EXPECT_EQ(models.default_model(), "");
  ASSERT_EQ(models.models_size(), 2);
  const v1::ModelStatus& mugl = models.models(0);
  EXPECT_EQ(mugl.name(), "mugl");
  EXPECT_EQ(mugl.default_version(), 1);
  EXPECT_EQ(mugl.labels().at("stable"), 1);
  ASSERT_EQ(mugl.versions_size(), 2);
  EXPECT_EQ(mugl.versions(0).state(), v1::MODEL_VERSION_STATE_AVAILABLE);
  EXPECT_EQ(mugl.versions(1).model_version(), "it-repo-v2");

  // Calls are counted per version.
  EXPECT_EQ(AwaitSample(server_->metrics_port(), "mugl_model_calls_total",
                        {"model=\"mugl\"", "version=\"1\""}, 2),
            2);
  EXPECT_EQ(
      SampleValue(*HttpGet(server_->metrics_port(), "/metrics"),
                  "mugl_model_version_state",
                  {"model=\"mugl\"", "state=\"available\"", "version=\"2\""}),
      1);
}

TEST_F(ModelRepositoryTest, HttpSelectorsAndModels) {
  DropIn("mugl", 1, 0);
  DropIn("mugl", 2, 1);
  ASSERT_NO_FATAL_FAILURE(Start());
  httplib::Client client("127.0.0.1", server_->http_port());
  httplib::Result models = client.Get("/v1/models");
  ASSERT_TRUE(models);
  EXPECT_EQ(models->status, 200);
  EXPECT_THAT(models->body, HasSubstr("\"defaultModel\":\"mugl\""));
  EXPECT_THAT(models->body, HasSubstr("MODEL_VERSION_STATE_AVAILABLE"));
  httplib::Result info = client.Get("/v1/model?model_version=2");
  ASSERT_TRUE(info);
  EXPECT_EQ(info->status, 200);
  EXPECT_THAT(info->body, HasSubstr("\"modelVersion\":\"it-repo-v2\""));
  httplib::Result missing =
      client.Get("/v1/actions?model=mugl&model_version=5");
  ASSERT_TRUE(missing);
  EXPECT_EQ(missing->status, 404);
  EXPECT_THAT(missing->body, HasSubstr("available versions: 2"));
  // DropIn made 1 and 2; the policy keeps the latest one: only 2 serves.
  httplib::Result generate = client.Post(
      "/v1/motions:generate",
      R"({"classId": 3, "count": 1, "seed": "5", "modelVersion": "2"})",
      "application/json");
  ASSERT_TRUE(generate);
  EXPECT_EQ(generate->status, 200);
  EXPECT_THAT(generate->body, HasSubstr("\"model\":\"mugl\""));
  EXPECT_THAT(generate->body, HasSubstr("\"version\":\"2\""));
  httplib::Result pinned_gone = client.Post(
      "/v1/motions:generate",
      R"({"classId": 3, "count": 1, "modelVersion": "1"})", "application/json");
  ASSERT_TRUE(pinned_gone);
  EXPECT_EQ(pinned_gone->status, 404);
}

TEST_F(ModelRepositoryTest, LoadCheckpointWritesIntoTheRepository) {
  DropIn("mugl", 1, 0);
  ASSERT_NO_FATAL_FAILURE(Start());
  v1::ModelInfo info;
  ASSERT_TRUE(LoadCheckpoint(*admin_, checkpoints_[1], "", &info).ok());
  EXPECT_EQ(info.model(), "mugl");
  EXPECT_EQ(info.version(), 2);
  EXPECT_EQ(info.model_version(), "it-repo-v2");
  EXPECT_TRUE(fs::exists(fs::path(root_) / "mugl" / "2" / "model.mugl"));
  StreamResult now = Generate(*stub_, MakeRequest(3, 1, 9));
  ASSERT_TRUE(now.status.ok());
  EXPECT_EQ(now.motions[0].version(), 2);

  // A corrupt file is refused and never reaches the repository.
  const std::string corrupt = root_ + "/corrupt.mugl";
  std::string bytes = *ReadFileBytes(checkpoints_[2]);
  bytes[bytes.size() / 2] ^= 0x5a;
  ASSERT_TRUE(WriteFileBytes(corrupt, bytes).ok());
  grpc::Status refused = LoadCheckpoint(*admin_, corrupt);
  EXPECT_EQ(refused.error_code(), grpc::StatusCode::FAILED_PRECONDITION);
  EXPECT_FALSE(fs::exists(fs::path(root_) / "mugl" / "3"));

  // A new model by name.
  grpc::ClientContext context;
  v1::LoadCheckpointRequest request;
  request.set_path(checkpoints_[2]);
  request.set_model("tuned");
  ASSERT_TRUE(admin_->LoadCheckpoint(&context, request, &info).ok());
  EXPECT_EQ(info.model(), "tuned");
  EXPECT_EQ(info.version(), 1);
  EXPECT_EQ(ListModels().models_size(), 2);

  // A repository that cannot be written (here: the model's directory is a
  // file) is FAILED_PRECONDITION; the server keeps serving.
  ASSERT_TRUE(WriteFileBytes(root_ + "/blocked", "a file").ok());
  grpc::ClientContext blocked_context;
  request.set_model("blocked");
  EXPECT_EQ(
      admin_->LoadCheckpoint(&blocked_context, request, &info).error_code(),
      grpc::StatusCode::FAILED_PRECONDITION);
  v1::GenerateRequest pinned = MakeRequest(3, 1, 9);
  pinned.set_model("mugl");
  EXPECT_TRUE(Generate(*stub_, pinned).status.ok());
}

TEST_F(ModelRepositoryTest, WithoutARepositoryLoadCheckpointAddsVersions) {
  server::ServerOptions options = TestServerOptions(checkpoints_[0]);
  server_ = StartServer(options);
  ASSERT_NE(server_, nullptr);
  stub_ = v1::MotionGenerator::NewStub(Connect(server_->port()));
  admin_ = v1::ModelAdmin::NewStub(Connect(server_->admin_port()));
  StreamResult first = Generate(*stub_, MakeRequest(3, 1, 9));
  ASSERT_TRUE(first.status.ok());
  EXPECT_EQ(first.motions[0].model(), "mugl");
  EXPECT_EQ(first.motions[0].version(), 1);
  v1::ModelInfo info;
  ASSERT_TRUE(LoadCheckpoint(*admin_, checkpoints_[1], "", &info).ok());
  EXPECT_EQ(info.version(), 2);
  v1::GenerateRequest old = MakeRequest(3, 1, 9);
  old.set_model_version("1");
  EXPECT_EQ(Generate(*stub_, old).status.error_code(),
            grpc::StatusCode::NOT_FOUND);
  EXPECT_EQ(Generate(*stub_, MakeRequest(3, 1, 9)).motions.at(0).version(), 2);
}

// Resident memory of the real binary over 20 load/unload cycles: each cycle
// drops a new version in and waits until the one before it is gone.
TEST_F(ModelRepositoryTest, UnloadedVersionsReturnTheirMemory) {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  GTEST_SKIP() << "a sanitizer's allocator keeps freed memory (quarantine, "
                  "shadow): resident memory says nothing here";
#endif
#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || \
    __has_feature(memory_sanitizer)
  GTEST_SKIP() << "a sanitizer's allocator keeps freed memory";
#endif
#endif
  DropIn("mugl", 1, 0);
  ServerProcess server({"--address=127.0.0.1:0", "--admin_address=127.0.0.1:0",
                        "--metrics_port=-1", "--warmup_motions=2",
                        "--model_repository=" + root_,
                        "--model_repository_poll_interval_s=0.05"});
  const std::string line = server.ReadLine();
  const int port = PortFrom(line, "port");
  ASSERT_GT(port, 0) << line;
  auto stub = v1::MotionGenerator::NewStub(Connect(port));
  auto await_only = [&](int64_t version) {
    const absl::Time deadline = absl::Now() + absl::Seconds(30);
    while (absl::Now() < deadline) {
      grpc::ClientContext context;
      v1::ListModelsResponse models;
      if (stub->ListModels(&context, v1::ListModelsRequest(), &models).ok() &&
          models.models_size() == 1 && models.models(0).versions_size() == 1 &&
          models.models(0).versions(0).version() == version &&
          models.models(0).versions(0).state() ==
              v1::MODEL_VERSION_STATE_AVAILABLE) {
        return true;
      }
      absl::SleepFor(absl::Milliseconds(20));
    }
    return false;
  };
  auto cycle = [&](int64_t version) {
    DropIn("mugl", version, static_cast<int>(version % 3));
    ASSERT_TRUE(await_only(version)) << "version " << version;
    // A call on it, so that its buffers are in use once.
    EXPECT_TRUE(Generate(*stub, MakeRequest(3, 4, version)).status.ok());
    fs::remove_all(fs::path(root_) / "mugl" / absl::StrCat(version - 1));
  };
  ASSERT_NO_FATAL_FAILURE(cycle(2));
  const int64_t first = ResidentBytes(server.pid());
  for (int64_t version = 3; version <= 21; ++version) {
    ASSERT_NO_FATAL_FAILURE(cycle(version));
  }
  const int64_t last = ResidentBytes(server.pid());
  ASSERT_GT(first, 0);
  std::printf("resident after the first cycle %.1f MB, after 20: %.1f MB\n",
              first / 1e6, last / 1e6);
  EXPECT_LT(last - first, 30 * 1000 * 1000)
      << "first " << first << " bytes, last " << last;
}

}  // namespace
}  // namespace mugl::testing
