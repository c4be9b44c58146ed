// The real server with the published MUGL weights (imported to a native
// checkpoint by the test; skipped when ../shared is absent): streamed motions
// equal the generator's for the same request, and ModelInfo describes the
// release.
#include "absl/strings/match.h"
#include "gtest/gtest.h"
#include "model/generator.h"
#include "tests/common/shared_data.h"
#include "tests/integration/integration_support.h"
#include "tests/server/test_checkpoints.h"

namespace mugl::testing {
namespace {

TEST(PublishedWeightsTest, ServesThePublishedModel) {
  MUGL_SKIP_WITHOUT_SHARED("model_199.pt");
  absl::StatusOr<std::string> path = PublishedCheckpointFile();
  ASSERT_TRUE(path.ok()) << path.status();
  server::ServerOptions options = TestServerOptions(*path);
  options.scheduler.max_batch_size = 4;  // the request spans batches
  std::unique_ptr<server::MuglServer> server = StartServer(options);
  ASSERT_NE(server, nullptr);
  auto stub = v1::MotionGenerator::NewStub(Connect(server->port()));

  v1::GenerateRequest request;
  request.set_class_name("Drink Water");
  request.set_count(6);
  request.set_seed(2024);
  request.set_viewpoint(1);
  request.set_include_rotations(true);
  StreamResult result = Generate(*stub, request);
  ASSERT_TRUE(result.status.ok()) << result.status.error_message();
  ASSERT_EQ(result.motions.size(), 6u);

  absl::StatusOr<std::unique_ptr<Generator>> reference = Generator::Load(*path);
  ASSERT_TRUE(reference.ok()) << reference.status();
  OutputOptions output;
  output.include_rotations = true;
  absl::StatusOr<std::vector<Motion>> expected =
      (*reference)->GenerateRequest(0, 2024, 6, 1, output);
  ASSERT_TRUE(expected.ok());
  for (size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(result.motions[i].class_name(), "drink water");
    EXPECT_EQ(result.motions[i].model_version(), "mugl-official-199");
    ExpectMotionEquals(result.motions[i], (*expected)[i], kPublishedTolerance);
  }

  // A two-person class by name.
  request.set_class_name("HUGGING");
  request.set_count(2);
  StreamResult two = Generate(*stub, request);
  ASSERT_TRUE(two.status.ok()) << two.status.error_message();
  EXPECT_EQ(two.motions[0].num_people(), 2);

  grpc::ClientContext context;
  v1::ModelInfo info;
  ASSERT_TRUE(stub->GetModelInfo(&context, {}, &info).ok());
  EXPECT_EQ(info.model_version(), "mugl-official-199");
  EXPECT_EQ(info.provenance().kind(), "imported");
  EXPECT_TRUE(
      absl::StrContains(info.provenance().source_file(), "model_199.pt"));
  EXPECT_EQ(info.provenance().source_sha256().size(), 64u);
  EXPECT_EQ(info.actions(0).name(), "drink water");
  EXPECT_EQ(info.actions(0).ntu_action(), 1);
  EXPECT_EQ(info.actions(119).ntu_action(), 120);
  EXPECT_EQ(info.num_viewpoints(), 3);
  EXPECT_EQ(info.joint_names_size(), 24);
}

}  // namespace
}  // namespace mugl::testing
