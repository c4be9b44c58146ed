// Health transitions (no model, loaded, draining) and every metric, scraped
// over HTTP from a real server on 127.0.0.1:0.
#include <grpcpp/generic/generic_stub.h>

#include <thread>

#include "absl/strings/match.h"
#include "absl/time/clock.h"
#include "gtest/gtest.h"
#include "model/generator.h"
#include "tests/integration/integration_support.h"
#include "tests/server/test_checkpoints.h"

namespace mugl::testing {
namespace {

// grpc.health.v1.Health/Check by hand (HealthCheckRequest{service} is field
// 1, HealthCheckResponse{status} field 1: 1 SERVING, 2 NOT_SERVING), so the
// test needs no generated health stubs.
int HealthStatus(const std::shared_ptr<grpc::Channel>& channel,
                 const std::string& service) {
  grpc::GenericStub stub(channel);
  grpc::CompletionQueue cq;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::seconds(10));
  std::string request;
  if (!service.empty()) {
    request.push_back(0x0a);
    request.push_back(static_cast<char>(service.size()));
    request += service;
  }
  grpc::Slice slice(request);
  grpc::ByteBuffer request_buffer(&slice, 1);
  grpc::ByteBuffer response;
  auto call = stub.PrepareUnaryCall(&context, "/grpc.health.v1.Health/Check",
                                    request_buffer, &cq);
  call->StartCall();
  grpc::Status status;
  call->Finish(&response, &status, reinterpret_cast<void*>(1));
  void* tag = nullptr;
  bool ok = false;
  cq.Next(&tag, &ok);
  cq.Shutdown();
  while (cq.Next(&tag, &ok)) {
  }
  if (!status.ok()) return -static_cast<int>(status.error_code());
  std::vector<grpc::Slice> slices;
  response.Dump(&slices);
  std::string bytes;
  for (const grpc::Slice& s : slices) {
    bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
  }
  if (bytes.size() == 2 && bytes[0] == 0x08) return bytes[1];
  return 0;  // UNKNOWN (default value, empty message)
}

constexpr int kServing = 1;
constexpr int kNotServing = 2;

class HealthMetricsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    absl::StatusOr<std::string> v1 = RandomCheckpointFile("health-v1", 51);
    absl::StatusOr<std::string> v2 = RandomCheckpointFile("health-v2", 52);
    ASSERT_TRUE(v1.ok() && v2.ok());
    v1_ = *v1;
    v2_ = *v2;
  }

  void Start(server::ServerOptions options) {
    server_ = StartServer(std::move(options));
    ASSERT_NE(server_, nullptr);
    channel_ = Connect(server_->port());
    stub_ = v1::MotionGenerator::NewStub(channel_);
    admin_ = v1::ModelAdmin::NewStub(Connect(server_->admin_port()));
  }

  std::string Scrape() {
    absl::StatusOr<std::string> body =
        HttpGet(server_->metrics_port(), "/metrics");
    EXPECT_TRUE(body.ok()) << body.status();
    return body.ok() ? *body : "";
  }

  std::string v1_, v2_;
  std::unique_ptr<server::MuglServer> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::MotionGenerator::Stub> stub_;
  std::unique_ptr<v1::ModelAdmin::Stub> admin_;
};

TEST_F(HealthMetricsTest, NotServingUntilAModelIsLoaded) {
  ASSERT_NO_FATAL_FAILURE(Start(TestServerOptions("")));
  EXPECT_EQ(HealthStatus(channel_, ""), kNotServing);
  EXPECT_EQ(HealthStatus(channel_, "mugl.v1.MotionGenerator"), kNotServing);
  EXPECT_EQ(Generate(*stub_, MakeRequest(0, 1, 1)).status.error_code(),
            grpc::StatusCode::UNAVAILABLE);
  grpc::ClientContext context;
  v1::ListActionsResponse actions;
  EXPECT_EQ(stub_->ListActions(&context, {}, &actions).error_code(),
            grpc::StatusCode::UNAVAILABLE);

  ASSERT_TRUE(LoadCheckpoint(*admin_, v1_).ok());
  EXPECT_EQ(HealthStatus(channel_, ""), kServing);
  EXPECT_EQ(HealthStatus(channel_, "mugl.v1.MotionGenerator"), kServing);
  EXPECT_TRUE(Generate(*stub_, MakeRequest(0, 1, 1)).status.ok());
}

TEST_F(HealthMetricsTest, DrainingRefusesNewCallsAndFinishesAdmittedOnes) {
  // Slow generation (the plain decoder, one motion per model call) so that
  // the stream is still being generated when draining starts.
  server::ServerOptions options = TestServerOptions(v1_);
  options.scheduler.max_batch_size = 1;
  options.registry.generator_options.path = DecodePath::kPlain;
  ASSERT_NO_FATAL_FAILURE(Start(options));
  EXPECT_EQ(HealthStatus(channel_, ""), kServing);
  grpc::ClientContext context;
  // Upsampled: slower to generate, and about 37 MB, so flow control keeps
  // the call open until the client reads it.
  v1::GenerateRequest request = MakeRequest(19, 256, 7);
  request.set_upsample(true);
  auto reader = stub_->Generate(&context, request);
  v1::Motion motion;
  ASSERT_TRUE(reader->Read(&motion));
  int received = 1;

  std::atomic<bool> drained{false};
  // Room for a loaded, sanitized run (the call outlasted 30 s under TSan
  // beside a build).
  std::thread shutdown(
      [&] { drained = server_->Shutdown(absl::Seconds(120)); });
  const absl::Time until = absl::Now() + absl::Seconds(10);
  while (HealthStatus(channel_, "") != kNotServing && absl::Now() < until) {
    absl::SleepFor(absl::Milliseconds(10));
  }
  EXPECT_EQ(HealthStatus(channel_, ""), kNotServing);
  EXPECT_EQ(HealthStatus(channel_, "mugl.v1.MotionGenerator"), kNotServing);
  // The stream is still admitted while the server drains.
  EXPECT_EQ(SampleValue(Scrape(), "mugl_active_generate_calls"), 1);
  StreamResult refused = Generate(*stub_, MakeRequest(0, 1, 1));
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::UNAVAILABLE);
  EXPECT_EQ(LoadCheckpoint(*admin_, v2_).error_code(),
            grpc::StatusCode::UNAVAILABLE);

  while (reader->Read(&motion)) ++received;
  EXPECT_TRUE(reader->Finish().ok());
  EXPECT_EQ(received, 256);
  shutdown.join();
  EXPECT_TRUE(drained);
}

TEST_F(HealthMetricsTest, DrainTimeoutCancelsWhatIsLeft) {
  server::ServerOptions options = TestServerOptions(v1_);
  options.scheduler.max_batch_delay = absl::Seconds(60);  // never runs
  ASSERT_NO_FATAL_FAILURE(Start(options));
  grpc::ClientContext context;
  auto reader = stub_->Generate(&context, MakeRequest(19, 4, 7));
  const absl::Time until = absl::Now() + absl::Seconds(10);
  while (server_->scheduler().queued_motions() == 0 && absl::Now() < until) {
    absl::SleepFor(absl::Milliseconds(5));
  }
  const absl::Time start = absl::Now();
  EXPECT_FALSE(server_->Shutdown(absl::Milliseconds(300)));
  EXPECT_LT(absl::Now() - start, absl::Seconds(10));
  v1::Motion motion;
  while (reader->Read(&motion)) {
  }
  EXPECT_FALSE(reader->Finish().ok());
}

TEST_F(HealthMetricsTest, EveryMetricIsExposedAndCounts) {
  server::ServerOptions options = TestServerOptions(v1_);
  options.scheduler.max_batch_size = 16;
  ASSERT_NO_FATAL_FAILURE(Start(options));
  std::string scrape = Scrape();
  EXPECT_EQ(
      SampleValue(scrape, "mugl_model_loads_total", {"result=\"success\""}), 1);
  EXPECT_EQ(
      SampleValue(scrape, "mugl_model_loads_total", {"result=\"failure\""}), 0);
  EXPECT_EQ(SampleValue(scrape, "mugl_model_info", {"version=\"health-v1\""}),
            1);
  EXPECT_EQ(SampleValue(scrape, "mugl_motions_generated_total"), 0);
  EXPECT_EQ(SampleValue(scrape, "mugl_queued_motions"), 0);

  // 5 calls of 4 motions and 2 refused calls.
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(Generate(*stub_, MakeRequest(i, 4, 10 + i)).status.ok());
  }
  EXPECT_FALSE(Generate(*stub_, MakeRequest(0, 0, 1)).status.ok());
  EXPECT_FALSE(Generate(*stub_, MakeRequest(999, 1, 1)).status.ok());
  grpc::ClientContext context;
  v1::ListActionsResponse actions;
  ASSERT_TRUE(stub_->ListActions(&context, {}, &actions).ok());
  EXPECT_FALSE(LoadCheckpoint(*admin_, "/nonexistent.mugl").ok());
  ASSERT_TRUE(LoadCheckpoint(*admin_, v2_).ok());

  // Calls are recorded when done, which may trail their statuses a little.
  EXPECT_EQ(AwaitSample(server_->metrics_port(),
                        "mugl_request_duration_seconds_count",
                        {"method=\"Generate\""}, 7),
            7);
  scrape = Scrape();
  EXPECT_EQ(SampleValue(scrape, "mugl_requests_total",
                        {"method=\"Generate\"", "code=\"OK\""}),
            5);
  EXPECT_EQ(SampleValue(scrape, "mugl_requests_total",
                        {"method=\"Generate\"", "code=\"INVALID_ARGUMENT\""}),
            2);
  EXPECT_EQ(SampleValue(scrape, "mugl_requests_total",
                        {"method=\"ListActions\"", "code=\"OK\""}),
            1);
  EXPECT_EQ(SampleValue(
                scrape, "mugl_requests_total",
                {"method=\"LoadCheckpoint\"", "code=\"FAILED_PRECONDITION\""}),
            1);
  EXPECT_EQ(SampleValue(scrape, "mugl_requests_total",
                        {"method=\"LoadCheckpoint\"", "code=\"OK\""}),
            1);
  EXPECT_EQ(SampleValue(scrape, "mugl_motions_generated_total"), 20);
  EXPECT_EQ(SampleValue(scrape, "mugl_request_duration_seconds_count",
                        {"method=\"Generate\""}),
            7);
  EXPECT_EQ(SampleValue(scrape, "mugl_time_to_first_motion_seconds_count"), 5);
  EXPECT_EQ(SampleValue(scrape, "mugl_queue_wait_seconds_count"), 20);
  EXPECT_GE(SampleValue(scrape, "mugl_model_call_duration_seconds_count"), 1);
  EXPECT_LE(SampleValue(scrape, "mugl_model_call_duration_seconds_count"), 5);
  EXPECT_EQ(SampleValue(scrape, "mugl_batch_size_sum"), 20);
  EXPECT_EQ(SampleValue(scrape, "mugl_batch_size_bucket", {"le=\"16\""}),
            SampleValue(scrape, "mugl_batch_size_count"));
  EXPECT_EQ(SampleValue(scrape, "mugl_queued_motions"), 0);
  EXPECT_EQ(SampleValue(scrape, "mugl_active_generate_calls"), 0);
  EXPECT_EQ(
      SampleValue(scrape, "mugl_model_loads_total", {"result=\"success\""}), 2);
  EXPECT_EQ(
      SampleValue(scrape, "mugl_model_loads_total", {"result=\"failure\""}), 1);
  EXPECT_EQ(SampleValue(scrape, "mugl_model_load_duration_seconds_count"), 3);
  EXPECT_EQ(SampleValue(scrape, "mugl_model_info", {"version=\"health-v2\""}),
            1);
  EXPECT_EQ(SampleValue(scrape, "mugl_model_info", {"version=\"health-v1\""}),
            -1);  // only the current model
  EXPECT_TRUE(absl::StrContains(scrape, "# TYPE mugl_requests_total counter"));
  EXPECT_TRUE(absl::StrContains(
      scrape, "# TYPE mugl_request_duration_seconds histogram"));
  EXPECT_TRUE(absl::StrContains(scrape, "# TYPE mugl_queued_motions gauge"));

  absl::StatusOr<std::string> missing = HttpGet(server_->metrics_port(), "/");
  EXPECT_FALSE(missing.ok());
}

// The metrics endpoint also listens on an IPv6 address (here bracketed), and
// then only there.
TEST_F(HealthMetricsTest, MetricsListenOnIpv6Loopback) {
  server::ServerOptions options = TestServerOptions(v1_);
  options.metrics_address = "[::1]:0";
  ASSERT_NO_FATAL_FAILURE(Start(options));
  absl::StatusOr<std::string> scrape =
      HttpGet(server_->metrics_port(), "/metrics", "::1");
  ASSERT_TRUE(scrape.ok()) << scrape.status();
  EXPECT_EQ(SampleValue(*scrape, "mugl_model_info", {"version=\"health-v1\""}),
            1);
  // Not on IPv4: the socket is bound to ::1 only.
  EXPECT_FALSE(HttpGet(server_->metrics_port(), "/metrics").ok());
}

}  // namespace
}  // namespace mugl::testing
