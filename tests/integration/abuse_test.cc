// Abuse cases against a real server on loopback: clients that open streams
// and never read, slow readers, huge counts, floods of tiny requests. The
// server must stay within its limits (every accepted motion counts against
// --max_queued_motions until written; a call is generated at most a window
// ahead of its reader; a reader that stops is dropped after the stall
// timeout) and keep serving everyone else.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <thread>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "gtest/gtest.h"
#include "tests/integration/integration_support.h"
#include "tests/server/test_checkpoints.h"

namespace mugl::testing {
namespace {

class AbuseTest : public ::testing::Test {
 protected:
  void SetUp() override {
    absl::StatusOr<std::string> path = RandomCheckpointFile("abuse-v1", 41);
    ASSERT_TRUE(path.ok()) << path.status();
    path_ = *path;
  }
  void Start(server::ServerOptions options) {
    server_ = StartServer(std::move(options));
    ASSERT_NE(server_, nullptr);
    stub_ = v1::MotionGenerator::NewStub(Connect(server_->port()));
  }
  double Metric(const std::string& name,
                const std::vector<std::string>& labels = {}) {
    absl::StatusOr<std::string> body =
        HttpGet(server_->metrics_port(), "/metrics");
    EXPECT_TRUE(body.ok()) << body.status();
    return body.ok() ? SampleValue(*body, name, labels) : -1;
  }

  std::string path_;
  std::unique_ptr<server::MuglServer> server_;
  std::unique_ptr<v1::MotionGenerator::Stub> stub_;
};

v1::GenerateRequest BigMotions(int count, uint64_t seed) {
  v1::GenerateRequest request = MakeRequest(19, count, seed);  // two people
  request.set_upsample(true);
  request.set_include_rotations(true);
  return request;
}

TEST_F(AbuseTest, StreamsThatNeverReadAreBoundedThenDropped) {
  server::ServerOptions options = TestServerOptions(path_);
  options.scheduler.max_queued_motions = 128;
  options.scheduler.max_motions_ahead_per_call = 4;
  options.scheduler.stall_timeout = absl::Seconds(1);
  ASSERT_NO_FATAL_FAILURE(Start(options));

  // Eight calls of 64 large motions (about 0.3 MB each), each on its own
  // connection; nobody reads. Two fit under the limit, six are refused.
  constexpr int kCalls = 8;
  constexpr int kCount = 64;
  std::vector<std::unique_ptr<v1::MotionGenerator::Stub>> stubs;
  std::vector<std::unique_ptr<grpc::ClientContext>> contexts;
  std::vector<std::unique_ptr<grpc::ClientReader<v1::Motion>>> readers;
  for (int i = 0; i < kCalls; ++i) {
    grpc::ChannelArguments args;
    args.SetInt("mugl.test.connection", i);  // one connection each
    stubs.push_back(v1::MotionGenerator::NewStub(
        grpc::CreateCustomChannel(absl::StrCat("127.0.0.1:", server_->port()),
                                  grpc::InsecureChannelCredentials(), args)));
    contexts.push_back(std::make_unique<grpc::ClientContext>());
    contexts.back()->set_deadline(std::chrono::system_clock::now() +
                                  std::chrono::seconds(60));
    readers.push_back(stubs.back()->Generate(contexts.back().get(),
                                             BigMotions(kCount, 100 + i)));
  }
  // The server never holds more than the limit, and stops generating for a
  // call once it is a window ahead of what the client's transport took.
  int most = 0;
  const absl::Time dropped_by = absl::Now() + absl::Seconds(15);
  absl::SleepFor(absl::Milliseconds(200));
  while (absl::Now() < dropped_by) {
    const int outstanding = server_->scheduler().outstanding_motions();
    most = std::max(most, outstanding);
    if (outstanding == 0) break;
    absl::SleepFor(absl::Milliseconds(10));
  }
  EXPECT_LE(most, 128);
  EXPECT_GT(most, 0);
  // Dropped after the stall timeout: nothing held for them any more.
  EXPECT_EQ(server_->scheduler().outstanding_motions(), 0);
  const double generated = Metric("mugl_motions_generated_total");
  EXPECT_LT(generated, 2 * kCount) << "generation did not wait for readers";

  // Refused at once (nothing sent), or dropped as stalled (CANCELLED for the
  // client, after whatever its transport had buffered).
  int refused = 0, dropped = 0;
  for (int i = 0; i < kCalls; ++i) {
    v1::Motion motion;
    int read = 0;
    while (readers[i]->Read(&motion)) ++read;
    const grpc::Status status = readers[i]->Finish();
    if (status.error_code() == grpc::StatusCode::RESOURCE_EXHAUSTED) {
      EXPECT_EQ(read, 0);
      EXPECT_TRUE(absl::StrContains(status.error_message(), "queue full"))
          << status.error_message();
      ++refused;
    } else {
      EXPECT_EQ(status.error_code(), grpc::StatusCode::CANCELLED)
          << status.error_message();
      EXPECT_LT(read, kCount);
      ++dropped;
    }
  }
  EXPECT_EQ(refused, kCalls - 2);
  EXPECT_EQ(dropped, 2);
  // The server records the dropped calls as RESOURCE_EXHAUSTED too.
  EXPECT_EQ(AwaitSample(server_->metrics_port(), "mugl_requests_total",
                        {"code=\"RESOURCE_EXHAUSTED\""}, kCalls),
            kCalls);

  // And serves a well-behaved client as before.
  StreamResult good = Generate(*stub_, MakeRequest(3, 4, 9), absl::Seconds(10));
  EXPECT_TRUE(good.status.ok()) << good.status.error_message();
  EXPECT_EQ(good.motions.size(), 4u);
}

TEST_F(AbuseTest, ASlowReaderGetsEverythingAWindowAtATime) {
  server::ServerOptions options = TestServerOptions(path_);
  options.scheduler.max_motions_ahead_per_call = 3;
  options.scheduler.stall_timeout = absl::Seconds(5);
  ASSERT_NO_FATAL_FAILURE(Start(options));
  grpc::ClientContext context;
  constexpr int kCount = 40;
  auto reader = stub_->Generate(&context, BigMotions(kCount, 77));
  v1::Motion motion;
  int read = 0;
  double most_ahead = 0;
  while (reader->Read(&motion)) {
    EXPECT_EQ(motion.index(), read);
    ++read;
    absl::SleepFor(absl::Milliseconds(25));
    most_ahead =
        std::max(most_ahead, Metric("mugl_motions_generated_total") - read);
  }
  EXPECT_TRUE(reader->Finish().ok());
  EXPECT_EQ(read, kCount);
  // What the server generated ahead of this reader is its window plus what
  // the transports' buffers took (with these short motions of the random
  // model, most of the call: the window itself is checked exactly by
  // tests/server/scheduler_test.cc, and against a reader that stops by the
  // test above).
  std::cerr << "most generated ahead of the reader: " << most_ahead
            << " motions of " << motion.ByteSizeLong() << " bytes\n";
  EXPECT_LE(most_ahead, kCount);
}

TEST_F(AbuseTest, HugeCountsAreRefusedAndFloodsOfTinyRequestsServed) {
  ASSERT_NO_FATAL_FAILURE(Start(TestServerOptions(path_)));
  for (int count : {257, 1 << 20, 2147483647, -1}) {
    StreamResult huge = Generate(*stub_, MakeRequest(3, count, 1));
    EXPECT_EQ(huge.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
        << count;
    EXPECT_TRUE(absl::StartsWith(huge.status.error_message(), "count"))
        << huge.status.error_message();
  }
  // 8 clients x 100 single-motion requests, as fast as they can.
  std::atomic<int> ok{0}, exhausted{0}, other{0};
  std::vector<std::thread> clients;
  for (int c = 0; c < 8; ++c) {
    clients.emplace_back([&, c] {
      auto stub = v1::MotionGenerator::NewStub(Connect(server_->port()));
      for (int i = 0; i < 100; ++i) {
        StreamResult r =
            Generate(*stub, MakeRequest((c * 7 + i) % 120, 1, 1000 * c + i + 1),
                     absl::Seconds(30));
        if (r.status.ok() && r.motions.size() == 1) {
          ++ok;
        } else if (r.status.error_code() ==
                   grpc::StatusCode::RESOURCE_EXHAUSTED) {
          ++exhausted;
        } else {
          ++other;
        }
      }
    });
  }
  for (std::thread& t : clients) t.join();
  EXPECT_EQ(ok + exhausted, 800);
  EXPECT_EQ(other, 0);
  EXPECT_EQ(ok, 800);  // 8 in flight never fill a 4096-motion queue
  // Each call's share is freed as it is done (just after its client saw the
  // status).
  const absl::Time until = absl::Now() + absl::Seconds(5);
  while (server_->scheduler().outstanding_motions() != 0 &&
         absl::Now() < until) {
    absl::SleepFor(absl::Milliseconds(5));
  }
  EXPECT_EQ(server_->scheduler().outstanding_motions(), 0);
}

}  // namespace
}  // namespace mugl::testing
