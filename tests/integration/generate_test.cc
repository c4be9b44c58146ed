// Generate, ListActions and GetModelInfo against a real server on
// 127.0.0.1:0 with a small random checkpoint: streamed content, every error
// case, limits at and past their edges, queue full, deadlines, cancellation.
#include <grpcpp/generic/generic_stub.h>

#include <atomic>
#include <thread>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/synchronization/notification.h"
#include "absl/time/clock.h"
#include "gtest/gtest.h"
#include "model/generator.h"
#include "tests/integration/integration_support.h"
#include "tests/server/test_checkpoints.h"

namespace mugl::testing {
namespace {

class GenerateTest : public ::testing::Test {
 protected:
  void SetUp() override {
    absl::StatusOr<std::string> path = RandomCheckpointFile("gen-v1", 31);
    ASSERT_TRUE(path.ok()) << path.status();
    path_ = *path;
  }

  void Start(server::ServerOptions options) {
    server_ = StartServer(std::move(options));
    ASSERT_NE(server_, nullptr);
    channel_ = Connect(server_->port());
    stub_ = v1::MotionGenerator::NewStub(channel_);
  }
  void Start() { Start(TestServerOptions(path_)); }

  std::unique_ptr<Generator> Reference() {
    absl::StatusOr<std::unique_ptr<Generator>> generator =
        Generator::Load(path_);
    EXPECT_TRUE(generator.ok()) << generator.status();
    return generator.ok() ? std::move(*generator) : nullptr;
  }

  std::string Scrape() {
    absl::StatusOr<std::string> body =
        HttpGet(server_->metrics_port(), "/metrics");
    EXPECT_TRUE(body.ok()) << body.status();
    return body.ok() ? *body : "";
  }

  std::string path_;
  std::unique_ptr<server::MuglServer> server_;
  std::shared_ptr<grpc::Channel> channel_;
  std::unique_ptr<v1::MotionGenerator::Stub> stub_;
};

TEST_F(GenerateTest, StreamsEveryMotionInOrderEqualToTheGenerator) {
  server::ServerOptions options = TestServerOptions(path_);
  options.scheduler.max_batch_size = 8;  // 20 motions: three batches
  ASSERT_NO_FATAL_FAILURE(Start(options));
  v1::GenerateRequest request = MakeRequest(19, 20, 1234);  // two people
  request.set_viewpoint(1);
  request.set_include_rotations(true);
  StreamResult result = Generate(*stub_, request);
  ASSERT_TRUE(result.status.ok()) << result.status.error_message();
  ASSERT_EQ(result.motions.size(), 20u);

  std::unique_ptr<Generator> reference = Reference();
  ASSERT_NE(reference, nullptr);
  OutputOptions output;
  output.include_rotations = true;
  absl::StatusOr<std::vector<Motion>> expected =
      reference->GenerateRequest(19, 1234, 20, 1, output);
  ASSERT_TRUE(expected.ok()) << expected.status();
  for (size_t i = 0; i < 20; ++i) {
    const v1::Motion& m = result.motions[i];
    EXPECT_EQ(m.index(), static_cast<int64_t>(i));
    EXPECT_EQ(m.class_name(), "class_019");
    EXPECT_EQ(m.model_version(), "gen-v1");
    EXPECT_EQ(m.viewpoint(), 1);
    EXPECT_EQ(m.num_people(), 2);
    EXPECT_FALSE(m.upsampled());
    EXPECT_FLOAT_EQ(m.fps(), 7.5f);
    EXPECT_EQ(m.rotations_size(), m.num_frames() * 2 * 24 * 4);
    ExpectMotionEquals(m, (*expected)[i], kRandomNetworkTolerance);
  }
}

TEST_F(GenerateTest, OutputOptionsMatchTheGenerator) {
  ASSERT_NO_FATAL_FAILURE(Start());
  v1::GenerateRequest request = MakeRequest(7, 3, 99);
  request.set_upsample(true);
  request.set_frame(v1::COORDINATE_FRAME_Y_UP_CENTERED);
  request.set_include_rotations(true);
  request.set_viewpoint(2);
  StreamResult result = Generate(*stub_, request);
  ASSERT_TRUE(result.status.ok()) << result.status.error_message();
  ASSERT_EQ(result.motions.size(), 3u);
  OutputOptions output;
  output.upsample = true;
  output.frame = CoordinateFrame::kYUpCentered;
  output.include_rotations = true;
  absl::StatusOr<std::vector<Motion>> expected =
      Reference()->GenerateRequest(7, 99, 3, 2, output);
  ASSERT_TRUE(expected.ok());
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_TRUE(result.motions[i].upsampled());
    EXPECT_EQ(result.motions[i].frame(), v1::COORDINATE_FRAME_Y_UP_CENTERED);
    EXPECT_FLOAT_EQ(result.motions[i].fps(), 30.0f);
    ExpectMotionEquals(result.motions[i], (*expected)[i],
                       kRandomNetworkTolerance);
  }
  // Without rotations the array is empty and the rest is unchanged.
  request.set_include_rotations(false);
  StreamResult bare = Generate(*stub_, request);
  ASSERT_TRUE(bare.status.ok());
  EXPECT_EQ(bare.motions[0].rotations_size(), 0);
  EXPECT_EQ(bare.motions[0].joints_size(), result.motions[0].joints_size());
}

TEST_F(GenerateTest, ClassNameAndAServerPickedSeedAreReproducible) {
  ASSERT_NO_FATAL_FAILURE(Start());
  v1::GenerateRequest request;
  request.set_class_name("  CLASS_005");
  request.set_count(4);
  StreamResult first = Generate(*stub_, request);
  ASSERT_TRUE(first.status.ok()) << first.status.error_message();
  ASSERT_EQ(first.motions.size(), 4u);
  const uint64_t seed = first.motions[0].seed();
  EXPECT_NE(seed, 0u);
  for (const v1::Motion& m : first.motions) {
    EXPECT_EQ(m.seed(), seed);
    EXPECT_EQ(m.class_id(), 5);
    EXPECT_EQ(m.class_name(), "class_005");
  }
  StreamResult again = Generate(*stub_, MakeRequest(5, 4, seed));
  ASSERT_TRUE(again.status.ok());
  for (size_t i = 0; i < 4; ++i) {
    ASSERT_EQ(again.motions[i].joints_size(), first.motions[i].joints_size());
    for (int k = 0; k < again.motions[i].joints_size(); ++k) {
      ASSERT_EQ(again.motions[i].joints(k), first.motions[i].joints(k));
    }
  }
  // Another call with seed 0 gets another seed.
  EXPECT_NE(Generate(*stub_, request).motions.at(0).seed(), seed);
}

TEST_F(GenerateTest, ConcurrentCallsGetTheirOwnMotions) {
  ASSERT_NO_FATAL_FAILURE(Start());
  std::unique_ptr<Generator> reference = Reference();
  ASSERT_NE(reference, nullptr);
  std::vector<StreamResult> results(8);
  std::vector<std::thread> threads;
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&, t] {
      results[t] = Generate(*stub_, MakeRequest(t * 15, 1 + t, 500 + t));
    });
  }
  for (std::thread& thread : threads) thread.join();
  for (int t = 0; t < 8; ++t) {
    ASSERT_TRUE(results[t].status.ok()) << results[t].status.error_message();
    ASSERT_EQ(results[t].motions.size(), static_cast<size_t>(1 + t));
    OutputOptions output;
    output.include_rotations = false;
    absl::StatusOr<std::vector<Motion>> expected =
        reference->GenerateRequest(t * 15, 500 + t, 1 + t, 0, output);
    ASSERT_TRUE(expected.ok());
    for (int i = 0; i <= t; ++i) {
      ExpectMotionEquals(results[t].motions[i], (*expected)[i],
                         kRandomNetworkTolerance);
    }
  }
}

TEST_F(GenerateTest, InvalidRequestsNameTheField) {
  server::ServerOptions options = TestServerOptions(path_);
  options.limits.max_count = 8;
  ASSERT_NO_FATAL_FAILURE(Start(options));
  EXPECT_TRUE(Generate(*stub_, MakeRequest(0, 8, 1)).status.ok());  // edge

  struct Case {
    v1::GenerateRequest request;
    std::string field;
  };
  std::vector<Case> cases;
  cases.push_back({MakeRequest(0, 9, 1), "count"});
  cases.push_back({MakeRequest(0, 0, 1), "count"});
  cases.push_back({MakeRequest(0, -3, 1), "count"});
  cases.push_back({MakeRequest(120, 1, 1), "class_id"});
  cases.push_back({MakeRequest(-1, 1, 1), "class_id"});
  v1::GenerateRequest name = MakeRequest(0, 1, 1);
  name.set_class_name("clas_005");
  cases.push_back({name, "class_name"});
  v1::GenerateRequest none = MakeRequest(0, 1, 1);
  none.clear_action();
  cases.push_back({none, "class_id or class_name"});
  v1::GenerateRequest view = MakeRequest(0, 1, 1);
  view.set_viewpoint(3);
  cases.push_back({view, "viewpoint"});
  view.set_viewpoint(-1);
  cases.push_back({view, "viewpoint"});
  v1::GenerateRequest frame = MakeRequest(0, 1, 1);
  frame.set_frame(static_cast<v1::CoordinateFrame>(7));
  cases.push_back({frame, "frame"});

  for (const Case& c : cases) {
    StreamResult result = Generate(*stub_, c.request);
    EXPECT_EQ(result.status.error_code(), grpc::StatusCode::INVALID_ARGUMENT)
        << c.request.ShortDebugString();
    EXPECT_TRUE(absl::StartsWith(result.status.error_message(), c.field))
        << result.status.error_message();
    EXPECT_TRUE(result.motions.empty());
  }
  StreamResult suggestion = Generate(*stub_, cases[5].request);
  EXPECT_TRUE(absl::StrContains(suggestion.status.error_message(), "class_005"))
      << suggestion.status.error_message();

  const double expected = static_cast<double>(cases.size() + 1);
  EXPECT_EQ(AwaitSample(server_->metrics_port(), "mugl_requests_total",
                        {"code=\"INVALID_ARGUMENT\"", "method=\"Generate\""},
                        expected),
            expected);
}

// Sends raw bytes as a Generate request; returns the call's status.
grpc::Status RawGenerate(const std::shared_ptr<grpc::Channel>& channel,
                         const std::string& bytes) {
  grpc::GenericStub stub(channel);
  grpc::CompletionQueue cq;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::seconds(10));
  grpc::Slice slice(bytes);
  grpc::ByteBuffer request(&slice, 1);
  grpc::ByteBuffer response;
  std::unique_ptr<grpc::GenericClientAsyncResponseReader> call =
      stub.PrepareUnaryCall(&context, "/mugl.v1.MotionGenerator/Generate",
                            request, &cq);
  call->StartCall();
  grpc::Status status;
  call->Finish(&response, &status, reinterpret_cast<void*>(1));
  void* tag = nullptr;
  bool ok = false;
  cq.Next(&tag, &ok);
  cq.Shutdown();
  while (cq.Next(&tag, &ok)) {
  }
  return status;
}

TEST_F(GenerateTest, OversizedAndGarbageMessagesAreRefusedAndServingGoesOn) {
  ASSERT_NO_FATAL_FAILURE(Start());
  v1::GenerateRequest huge = MakeRequest(0, 1, 1);
  huge.set_class_name(std::string(100 * 1024, 'x'));
  EXPECT_EQ(Generate(*stub_, huge).status.error_code(),
            grpc::StatusCode::RESOURCE_EXHAUSTED);

  v1::GenerateRequest at_limit = MakeRequest(0, 1, 1);
  at_limit.set_class_name(std::string(60 * 1024, 'x'));  // under 64 KiB
  EXPECT_EQ(Generate(*stub_, at_limit).status.error_code(),
            grpc::StatusCode::INVALID_ARGUMENT);  // read, then refused

  for (const std::string& garbage :
       {std::string("\xff\xff\xff\xff\xff\xff\xff\xff\xff\xff\x01", 11),
        std::string("\x0f\x01\x02", 3), std::string("\x12\x7f", 2)}) {
    grpc::Status status = RawGenerate(channel_, garbage);
    EXPECT_FALSE(status.ok());
    EXPECT_NE(status.error_code(), grpc::StatusCode::UNAVAILABLE);
  }
  StreamResult after = Generate(*stub_, MakeRequest(3, 2, 3));
  EXPECT_TRUE(after.status.ok()) << after.status.error_message();
  EXPECT_EQ(after.motions.size(), 2u);
}

TEST_F(GenerateTest, QueueFullIsResourceExhaustedAtOnce) {
  server::ServerOptions options = TestServerOptions(path_);
  options.scheduler.max_queued_motions = 4;
  options.scheduler.max_batch_delay = absl::Seconds(30);  // work stays queued
  ASSERT_NO_FATAL_FAILURE(Start(options));
  grpc::ClientContext holder_context;
  std::thread holder([&] {
    auto reader = stub_->Generate(&holder_context, MakeRequest(0, 4, 1));
    v1::Motion motion;
    while (reader->Read(&motion)) {
    }
    EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::CANCELLED);
  });
  const absl::Time wait_until = absl::Now() + absl::Seconds(10);
  while (server_->scheduler().queued_motions() < 4 &&
         absl::Now() < wait_until) {
    absl::SleepFor(absl::Milliseconds(5));
  }
  ASSERT_EQ(server_->scheduler().queued_motions(), 4);

  const absl::Time start = absl::Now();
  StreamResult refused = Generate(*stub_, MakeRequest(1, 1, 2));
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  EXPECT_TRUE(absl::StrContains(refused.status.error_message(), "queue full"));
  EXPECT_LT(absl::Now() - start, absl::Seconds(2));

  holder_context.TryCancel();
  holder.join();
  const absl::Time drained_by = absl::Now() + absl::Seconds(10);
  while (server_->scheduler().queued_motions() != 0 &&
         absl::Now() < drained_by) {
    absl::SleepFor(absl::Milliseconds(5));
  }
  EXPECT_EQ(server_->scheduler().queued_motions(), 0);
  EXPECT_EQ(AwaitSample(server_->metrics_port(), "mugl_requests_total",
                        {"code=\"RESOURCE_EXHAUSTED\""}, 1),
            1);
}

// Slow generation for the mid-stream tests: the plain decoder, one motion
// per model call, upsampled with rotations.
server::ServerOptions SlowOptions(const std::string& path) {
  server::ServerOptions options = TestServerOptions(path);
  options.scheduler.max_batch_size = 1;
  options.scheduler.max_batch_delay = absl::ZeroDuration();
  options.registry.generator_options.path = DecodePath::kPlain;
  return options;
}

v1::GenerateRequest SlowRequest() {
  v1::GenerateRequest request = MakeRequest(19, 256, 5);
  request.set_upsample(true);
  request.set_include_rotations(true);
  return request;
}

// Waits until mugl_motions_generated_total stops growing; returns it.
double SettledMotionsGenerated(GenerateTest* test,
                               const std::function<std::string()>& scrape) {
  double last = -2;
  for (int i = 0; i < 50; ++i) {
    const double now = SampleValue(scrape(), "mugl_motions_generated_total");
    if (now == last) return now;
    last = now;
    absl::SleepFor(absl::Milliseconds(100));
  }
  return last;
}

TEST_F(GenerateTest, CancellationMidStreamStopsGeneration) {
  ASSERT_NO_FATAL_FAILURE(Start(SlowOptions(path_)));
  grpc::ClientContext context;
  auto reader = stub_->Generate(&context, SlowRequest());
  v1::Motion motion;
  int received = 0;
  while (received < 2 && reader->Read(&motion)) ++received;
  ASSERT_EQ(received, 2);
  context.TryCancel();
  while (reader->Read(&motion)) ++received;
  EXPECT_EQ(reader->Finish().error_code(), grpc::StatusCode::CANCELLED);
  EXPECT_LT(received, 256);

  const double generated =
      SettledMotionsGenerated(this, [this] { return Scrape(); });
  EXPECT_LT(generated, 256) << "generation went on after the cancel";
  EXPECT_EQ(server_->scheduler().queued_motions(), 0);
  // The server records the call as cancelled once it is done.
  const absl::Time until = absl::Now() + absl::Seconds(5);
  while (SampleValue(Scrape(), "mugl_requests_total",
                     {"code=\"CANCELLED\"", "method=\"Generate\""}) != 1 &&
         absl::Now() < until) {
    absl::SleepFor(absl::Milliseconds(20));
  }
  EXPECT_EQ(SampleValue(Scrape(), "mugl_requests_total",
                        {"code=\"CANCELLED\"", "method=\"Generate\""}),
            1);
  // And keeps serving.
  EXPECT_TRUE(Generate(*stub_, MakeRequest(0, 1, 1)).status.ok());
}

TEST_F(GenerateTest, DeadlineMidStreamStopsGeneration) {
  ASSERT_NO_FATAL_FAILURE(Start(SlowOptions(path_)));
  // The deadline must fall after the first motion and before the last: a
  // short one first, longer ones on a machine too loaded (or sanitized) to
  // send a motion in time. 256 upsampled motions one at a time on the plain
  // path take far longer than the longest.
  int received = 0;
  double generated_before = 0;
  for (int deadline_ms : {300, 1500, 5000}) {
    generated_before =
        SettledMotionsGenerated(this, [this] { return Scrape(); });
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() +
                         std::chrono::milliseconds(deadline_ms));
    auto reader = stub_->Generate(&context, SlowRequest());
    v1::Motion motion;
    received = 0;
    while (reader->Read(&motion)) ++received;
    EXPECT_EQ(reader->Finish().error_code(),
              grpc::StatusCode::DEADLINE_EXCEEDED);
    if (received > 0) break;
  }
  EXPECT_GT(received, 0) << "the deadline should pass mid-stream";
  EXPECT_LT(received, 256);
  const double generated =
      SettledMotionsGenerated(this, [this] { return Scrape(); });
  EXPECT_LT(generated - generated_before, 256)
      << "generation went on after the deadline";
  EXPECT_EQ(server_->scheduler().queued_motions(), 0);
}

// The model fails mid-stream for one call (a fake model call, the server's
// scheduler seam): that call gets INTERNAL after the motions already
// generated, and a call running beside it completes.
TEST_F(GenerateTest, AModelFailureMidStreamEndsOnlyThatCall) {
  constexpr uint64_t kFailingSeed = 4242;
  struct Fault {
    absl::Notification reached;  // the failing model call started
    absl::Notification release;  // it may fail now
  };
  auto fault = std::make_shared<Fault>();
  server::ServerOptions options = TestServerOptions(path_);
  options.scheduler.max_batch_size = 4;
  options.scheduler.model_call = [fault](const server::LoadedModel& model,
                                         absl::Span<const MotionSpec> specs)
      -> absl::StatusOr<std::vector<Motion>> {
    for (const MotionSpec& spec : specs) {
      if (spec.seed == kFailingSeed && spec.index >= 4) {
        if (!fault->reached.HasBeenNotified()) fault->reached.Notify();
        fault->release.WaitForNotificationWithTimeout(absl::Seconds(30));
        return absl::InternalError("injected fault");
      }
    }
    return model.generator->Generate(specs);
  };
  ASSERT_NO_FATAL_FAILURE(Start(options));

  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::seconds(60));
  auto failing = stub_->Generate(&context, MakeRequest(3, 8, kFailingSeed));
  // Motions 0-3 are generated and sent; the batch of 4-7 waits in the fake
  // until the other call is queued behind it.
  ASSERT_TRUE(fault->reached.WaitForNotificationWithTimeout(absl::Seconds(30)));
  v1::Motion motion;
  int read = 0;
  while (read < 4 && failing->Read(&motion)) {
    EXPECT_EQ(motion.index(), read);
    ++read;
  }
  if (read < 4) fault->release.Notify();
  ASSERT_EQ(read, 4);
  StreamResult beside;
  std::thread other([&] {
    beside = Generate(*stub_, MakeRequest(5, 6, 77), absl::Seconds(60));
  });
  const absl::Time until = absl::Now() + absl::Seconds(30);
  while (server_->scheduler().queued_motions() < 6 && absl::Now() < until) {
    absl::SleepFor(absl::Milliseconds(1));
  }
  EXPECT_EQ(server_->scheduler().queued_motions(), 6);
  fault->release.Notify();

  while (failing->Read(&motion)) ++read;  // nothing more
  const grpc::Status status = failing->Finish();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::INTERNAL)
      << status.error_message();
  EXPECT_TRUE(absl::StrContains(status.error_message(),
                                "the model failed: injected fault"))
      << status.error_message();
  EXPECT_EQ(read, 4);

  other.join();
  EXPECT_TRUE(beside.status.ok()) << beside.status.error_message();
  EXPECT_EQ(beside.motions.size(), 6u);
}

TEST_F(GenerateTest, ListActionsAndModelInfoDescribeTheModel) {
  ASSERT_NO_FATAL_FAILURE(Start());
  grpc::ClientContext list_context;
  v1::ListActionsResponse actions;
  ASSERT_TRUE(
      stub_->ListActions(&list_context, v1::ListActionsRequest(), &actions)
          .ok());
  ASSERT_EQ(actions.actions_size(), 120);
  EXPECT_EQ(actions.model_version(), "gen-v1");
  EXPECT_EQ(actions.actions(19).id(), 19);
  EXPECT_EQ(actions.actions(19).name(), "class_019");
  EXPECT_EQ(actions.actions(19).num_people(), 2);
  EXPECT_EQ(actions.actions(0).num_people(), 1);

  grpc::ClientContext info_context;
  v1::ModelInfo info;
  ASSERT_TRUE(
      stub_->GetModelInfo(&info_context, v1::GetModelInfoRequest(), &info)
          .ok());
  std::unique_ptr<Generator> reference = Reference();
  EXPECT_EQ(info.model_version(), "gen-v1");
  EXPECT_EQ(info.content_sha256(), reference->content_checksum());
  EXPECT_EQ(info.provenance().kind(), "random");
  EXPECT_FALSE(info.provenance().details_json().empty());
  EXPECT_EQ(info.sizes().num_classes(), 120);
  EXPECT_EQ(info.sizes().num_joints(), 24);
  EXPECT_EQ(info.sizes().latent_dim(), 352);
  EXPECT_FLOAT_EQ(info.fps(), 7.5f);
  EXPECT_FLOAT_EQ(info.length_threshold(), 0.975f);
  EXPECT_EQ(info.num_viewpoints(), 3);
  ASSERT_EQ(info.joint_names_size(), 24);
  EXPECT_EQ(info.joint_names(0), "pelvis");
  EXPECT_EQ(info.joint_names(15), "head");
  EXPECT_EQ(info.joint_names(23), "left_eye");
  ASSERT_EQ(info.parents_size(), 24);
  EXPECT_EQ(info.parents(0), -1);
  for (int j = 1; j < 24; ++j) EXPECT_LT(info.parents(j), j);
  ASSERT_EQ(info.rest_pose_size(), 72);
  for (int k = 0; k < 72; ++k) {
    EXPECT_EQ(info.rest_pose(k), reference->manifest().rest_pose[k]);
  }
  EXPECT_EQ(info.actions_size(), 120);
  EXPECT_EQ(info.checkpoint_path(), path_);
  EXPECT_FALSE(info.loaded_utc().empty());
}

TEST_F(GenerateTest, MaxConnectionAgeNeverFailsACall) {
  server::ServerOptions options = TestServerOptions(path_);
  options.max_connection_age = absl::Milliseconds(300);
  options.max_connection_age_grace = absl::Seconds(5);
  ASSERT_NO_FATAL_FAILURE(Start(options));
  // Calls for 1.5 s (about five connection lifetimes), at most 2000 calls.
  int calls = 0;
  int failures = 0;
  int retried = 0;
  std::string last_error;
  const absl::Time until = absl::Now() + absl::Milliseconds(1500);
  while (absl::Now() < until && calls < 2000) {
    StreamResult result =
        Generate(*stub_, MakeRequest(calls % 120, 2, calls + 1));
    // A call that races the server's GOAWAY can end UNAVAILABLE before the
    // server saw it; gRPC clients retry those (mugl-loadgen does).
    if (result.status.error_code() == grpc::StatusCode::UNAVAILABLE) {
      ++retried;
      result = Generate(*stub_, MakeRequest(calls % 120, 2, calls + 1));
    }
    ++calls;
    if (!result.status.ok() || result.motions.size() != 2) {
      ++failures;
      last_error = absl::StrCat(result.status.error_code(), ": ",
                                result.status.error_message());
    }
  }
  EXPECT_GT(calls, 5);
  EXPECT_EQ(failures, 0) << "of " << calls << "; last: " << last_error;
  EXPECT_LE(retried, 2) << "of " << calls;
}

// One server reflection request (list_services), as raw protobuf bytes:
// ServerReflectionRequest { list_services = "" } (field 7).
TEST_F(GenerateTest, ReflectionListsTheServices) {
  ASSERT_NO_FATAL_FAILURE(Start());
  grpc::GenericStub stub(channel_);
  grpc::CompletionQueue cq;
  grpc::ClientContext context;
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::seconds(10));
  grpc::Slice slice(std::string("\x3a\x00", 2));
  grpc::ByteBuffer request(&slice, 1);
  grpc::ByteBuffer response;
  auto call = stub.PrepareUnaryCall(
      &context,
      "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo", request,
      &cq);
  call->StartCall();
  grpc::Status status;
  call->Finish(&response, &status, reinterpret_cast<void*>(1));
  void* tag = nullptr;
  bool ok = false;
  ASSERT_TRUE(cq.Next(&tag, &ok));
  cq.Shutdown();
  while (cq.Next(&tag, &ok)) {
  }
  ASSERT_TRUE(status.ok()) << status.error_message();
  std::vector<grpc::Slice> slices;
  ASSERT_TRUE(response.Dump(&slices).ok());
  std::string bytes;
  for (const grpc::Slice& s : slices) {
    bytes.append(reinterpret_cast<const char*>(s.begin()), s.size());
  }
  EXPECT_TRUE(absl::StrContains(bytes, "mugl.v1.MotionGenerator"));
  EXPECT_TRUE(absl::StrContains(bytes, "grpc.health.v1.Health"));
}

}  // namespace
}  // namespace mugl::testing
