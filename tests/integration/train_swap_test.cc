// A checkpoint trained by mugl-train's engine hot-swaps into a running
// server: train a few steps on a tiny data file distilled from the serving
// model, load the result through ModelAdmin.LoadCheckpoint, and see the new
// version reported and served.
#include <unistd.h>

#include "absl/strings/match.h"
#include "gtest/gtest.h"
#include "model/generator.h"
#include "tests/integration/integration_support.h"
#include "tests/server/test_checkpoints.h"
#include "train/dataset.h"
#include "train/dataset_distill.h"
#include "train/trainer.h"

namespace mugl::testing {
namespace {

TEST(TrainSwapTest, TrainedCheckpointSwapsInAndServes) {
  absl::StatusOr<std::string> base = RandomCheckpointFile("train-base", 51);
  ASSERT_TRUE(base.ok()) << base.status();
  const std::string dir = MakeTempDir();

  // A tiny data file from the serving model itself.
  {
    GeneratorOptions g;
    g.num_threads = 1;
    absl::StatusOr<std::unique_ptr<Generator>> teacher =
        Generator::Load(*base, g);
    ASSERT_TRUE(teacher.ok()) << teacher.status();
    DistillOptions d;
    d.per_class = 8;
    d.seed = 2;
    d.classes = {0, 19, 56};
    absl::StatusOr<DistilledData> data = DistillDataset(**teacher, d);
    ASSERT_TRUE(data.ok()) << data.status();
    ASSERT_TRUE(WriteMotionDataset(dir + "/data.h5", data->train).ok());
  }
  TrainOptions o;
  o.data_path = dir + "/data.h5";
  o.out_dir = dir + "/run";
  o.init_checkpoint = *base;
  o.model_version = "train-swap";
  o.batch_size = 8;
  o.epochs = 2;
  o.threads = 1;
  o.lr = 0.003;
  o.save_every = 0;
  absl::StatusOr<std::unique_ptr<Trainer>> trainer = Trainer::Create(o);
  ASSERT_TRUE(trainer.ok()) << trainer.status();
  absl::StatusOr<TrainSummary> summary = (*trainer)->Run(nullptr, {});
  ASSERT_TRUE(summary.ok()) << summary.status();
  const std::string trained = summary->last_checkpoint;

  std::unique_ptr<server::MuglServer> server =
      StartServer(TestServerOptions(*base));
  ASSERT_NE(server, nullptr);
  auto admin = v1::ModelAdmin::NewStub(Connect(server->admin_port()));
  auto stub = v1::MotionGenerator::NewStub(Connect(server->port()));

  v1::ModelInfo info;
  grpc::Status load = LoadCheckpoint(*admin, trained, "", &info);
  ASSERT_TRUE(load.ok()) << load.error_message();
  EXPECT_EQ(info.model_version(), "train-swap-e2-s6");
  EXPECT_EQ(info.provenance().kind(), "trained");
  EXPECT_TRUE(
      absl::StrContains(info.provenance().details_json(), "\"global_step\":6"));
  {
    grpc::ClientContext context;
    v1::ModelInfo current;
    ASSERT_TRUE(
        stub->GetModelInfo(&context, v1::GetModelInfoRequest(), &current).ok());
    EXPECT_EQ(current.model_version(), "train-swap-e2-s6");
  }
  v1::GenerateRequest request = MakeRequest(19, 2, 7);
  request.set_include_rotations(true);
  StreamResult result = Generate(*stub, request);
  ASSERT_TRUE(result.status.ok()) << result.status.error_message();
  ASSERT_EQ(result.motions.size(), 2u);
  absl::StatusOr<std::unique_ptr<Generator>> local = Generator::Load(trained);
  ASSERT_TRUE(local.ok());
  absl::StatusOr<std::vector<Motion>> expected =
      (*local)->GenerateRequest(19, 7, 2, 0, OutputOptions{});
  ASSERT_TRUE(expected.ok());
  for (int i = 0; i < 2; ++i) {
    EXPECT_EQ(result.motions[i].model_version(), "train-swap-e2-s6");
    ExpectMotionEquals(result.motions[i], (*expected)[i],
                       kRandomNetworkTolerance);
  }
  server->Shutdown(absl::Seconds(5));
}

}  // namespace
}  // namespace mugl::testing
