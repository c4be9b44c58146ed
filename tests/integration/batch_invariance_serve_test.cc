// Batch invariance through a real server (in-process on 127.0.0.1 port 0):
// one request repeated while four threads send other requests, so that its
// motions are batched with different others, at different positions and
// batch sizes, every time; each repeat's joints, trajectory and rotations
// must be the bytes of the same motions generated alone by the generator.
// With a random checkpoint and, when ../shared is present, the published
// weights.
#include <atomic>
#include <cstring>
#include <thread>

#include "absl/time/clock.h"
#include "gtest/gtest.h"
#include "model/generator.h"
#include "tests/common/shared_data.h"
#include "tests/integration/integration_support.h"
#include "tests/server/test_checkpoints.h"

namespace mugl::testing {
namespace {

bool SameBytes(const google::protobuf::RepeatedField<float>& streamed,
               const std::vector<float>& expected) {
  return static_cast<size_t>(streamed.size()) == expected.size() &&
         (expected.empty() ||
          std::memcmp(streamed.data(), expected.data(),
                      expected.size() * sizeof(float)) == 0);
}

void ExpectInvariantUnderLoad(const std::string& checkpoint_path) {
  server::ServerOptions options = TestServerOptions(checkpoint_path);
  options.scheduler.max_batch_size = 64;
  std::unique_ptr<server::MuglServer> server = StartServer(options);
  ASSERT_NE(server, nullptr);

  // The motions alone: one at a time, on one thread.
  auto reference = Generator::Load(checkpoint_path, {DecodePath::kFast, 1});
  ASSERT_TRUE(reference.ok()) << reference.status();
  constexpr int kCount = 6;
  v1::GenerateRequest target = MakeRequest(19, kCount, 4242);  // two people
  target.set_viewpoint(1);
  target.set_include_rotations(true);
  target.set_upsample(true);
  OutputOptions output;
  output.include_rotations = true;
  output.upsample = true;
  std::vector<Motion> alone;
  for (int i = 0; i < kCount; ++i) {
    auto motion = (*reference)->GenerateRequest(19, 4242, 1, 1, output, i);
    ASSERT_TRUE(motion.ok()) << motion.status();
    alone.push_back(std::move((*motion)[0]));
  }

  // Four threads of other requests (mixed classes, counts 1 to 16, options),
  // each bounded in calls and time.
  std::atomic<bool> stop{false};
  std::atomic<int> load_calls{0}, load_failures{0};
  std::vector<std::thread> load;
  const absl::Time give_up = absl::Now() + absl::Seconds(60);
  for (int t = 0; t < 4; ++t) {
    load.emplace_back([&, t] {
      auto stub = v1::MotionGenerator::NewStub(Connect(server->port()));
      for (int call = 0; call < 2000 && !stop.load() && absl::Now() < give_up;
           ++call) {
        v1::GenerateRequest request = MakeRequest(
            (call * 31 + t * 7) % 120, 1 + (call + t) % 16, 1 + call * 4 + t);
        request.set_include_rotations(call % 2 == 0);
        request.set_frame(call % 3 == 0 ? v1::COORDINATE_FRAME_Y_UP_CENTERED
                                        : v1::COORDINATE_FRAME_CAMERA);
        StreamResult result = Generate(*stub, request, absl::Seconds(30));
        load_calls.fetch_add(1);
        if (!result.status.ok()) load_failures.fetch_add(1);
      }
    });
  }

  auto stub = v1::MotionGenerator::NewStub(Connect(server->port()));
  for (int repeat = 0; repeat < 30; ++repeat) {
    StreamResult result = Generate(*stub, target, absl::Seconds(30));
    ASSERT_TRUE(result.status.ok()) << result.status.error_message();
    ASSERT_EQ(result.motions.size(), static_cast<size_t>(kCount));
    for (int i = 0; i < kCount; ++i) {
      const v1::Motion& m = result.motions[i];
      ASSERT_EQ(m.num_frames(), alone[i].num_frames);
      EXPECT_TRUE(SameBytes(m.joints(), alone[i].joints))
          << "repeat " << repeat << ", motion " << i;
      EXPECT_TRUE(SameBytes(m.trajectory(), alone[i].trajectory))
          << "repeat " << repeat << ", motion " << i;
      EXPECT_TRUE(SameBytes(m.rotations(), alone[i].rotations))
          << "repeat " << repeat << ", motion " << i;
    }
  }
  stop.store(true);
  for (std::thread& thread : load) thread.join();
  EXPECT_GT(load_calls.load(), 0);
  EXPECT_EQ(load_failures.load(), 0);
}

TEST(BatchInvarianceServeTest, ARequestUnderLoadIsBitwiseItsMotionsAlone) {
  absl::StatusOr<std::string> path = RandomCheckpointFile("invariance-v1", 47);
  ASSERT_TRUE(path.ok()) << path.status();
  ExpectInvariantUnderLoad(*path);
}

TEST(BatchInvarianceServeTest, WithThePublishedWeights) {
  MUGL_SKIP_WITHOUT_SHARED("model_199.pt");
  absl::StatusOr<std::string> path = PublishedCheckpointFile();
  ASSERT_TRUE(path.ok()) << path.status();
  ExpectInvariantUnderLoad(*path);
}

}  // namespace
}  // namespace mugl::testing
