// GenerateCall, the one Generate call life both edges use, against a fake
// transport over a real registry and scheduler (a small random checkpoint):
// motions in index order with one write in flight, the last ending the call,
// refusals through Finish, cancellation, a synchronous transport without
// recursion, a motion limit giving the request's first motions, and the
// admission released exactly once by Done.
#include "server/core/generate_call.h"

#include <memory>
#include <string>
#include <vector>

#include "absl/synchronization/mutex.h"
#include "absl/time/clock.h"
#include "gtest/gtest.h"
#include "server/batching/scheduler.h"
#include "server/core/call_admission.h"
#include "server/models/model_registry.h"
#include "server/ops/metrics.h"
#include "tests/server/test_checkpoints.h"

namespace mugl::server {
namespace {

// Records what the call asks of it. Writes complete at once (`sync`) or
// when the test says so.
class FakeTransport final : public CallTransport {
 public:
  explicit FakeTransport(bool sync) : sync_(sync) {}

  bool StartWrite(const GenerateCall&, const Motion& motion,
                  bool last) override {
    absl::MutexLock lock(&mu_);
    EXPECT_FALSE(in_flight_) << "a second write while one is in flight";
    indices_.push_back(motion.index);
    if (last) ended_ = absl::OkStatus();
    if (!sync_ && !last) in_flight_ = true;
    return sync_;
  }
  void Finish(const GenerateCall&, const absl::Status& status) override {
    absl::MutexLock lock(&mu_);
    EXPECT_FALSE(ended_.has_value()) << "the call ended twice";
    ended_ = status;
  }
  void Cancel() override {
    absl::MutexLock lock(&mu_);
    ++cancels_;
  }
  std::string peer() const override { return "test"; }

  // Waits for a write in flight (async transports) or the end.
  bool AwaitWriteOrEnd(absl::Duration timeout = absl::Seconds(30)) {
    absl::MutexLock lock(&mu_);
    auto ready = [this]() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
      return in_flight_ || ended_.has_value();
    };
    return mu_.AwaitWithTimeout(absl::Condition(&ready), timeout);
  }
  bool AwaitEnd(absl::Duration timeout = absl::Seconds(30)) {
    absl::MutexLock lock(&mu_);
    auto ended = [this]() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
      return ended_.has_value();
    };
    return mu_.AwaitWithTimeout(absl::Condition(&ended), timeout);
  }
  // Completes the write in flight (outside the transport's lock).
  bool CompleteWrite(GenerateCall& call, bool ok) {
    {
      absl::MutexLock lock(&mu_);
      if (!in_flight_) return false;
      in_flight_ = false;
    }
    call.WriteDone(ok);
    return true;
  }

  std::vector<int64_t> indices() {
    absl::MutexLock lock(&mu_);
    return indices_;
  }
  std::optional<absl::Status> ended() {
    absl::MutexLock lock(&mu_);
    return ended_;
  }

 private:
  const bool sync_;
  absl::Mutex mu_;
  bool in_flight_ ABSL_GUARDED_BY(mu_) = false;
  std::vector<int64_t> indices_ ABSL_GUARDED_BY(mu_);
  std::optional<absl::Status> ended_ ABSL_GUARDED_BY(mu_);
  int cancels_ ABSL_GUARDED_BY(mu_) = 0;
};

class GenerateCallTest : public ::testing::Test {
 protected:
  void SetUp() override {
    metrics_ = std::make_unique<ServerMetrics>(8);
    registry_ =
        std::make_unique<ModelRegistry>(ModelRegistryOptions(), metrics_.get());
    absl::StatusOr<std::string> path =
        testing::RandomCheckpointFile("generate-call", 31);
    ASSERT_TRUE(path.ok()) << path.status();
    ASSERT_TRUE(registry_->Load(*path).ok());
    SchedulerOptions scheduler;
    scheduler.max_batch_size = 8;
    scheduler.max_motions_ahead_per_call = 4;
    scheduler_ = std::make_unique<BatchScheduler>(scheduler, metrics_.get());
    admission_ = std::make_unique<CallAdmission>(metrics_.get());
    deps_.registry = registry_.get();
    deps_.scheduler = scheduler_.get();
    deps_.admission = admission_.get();
    deps_.metrics = metrics_.get();
  }
  void TearDown() override { scheduler_->Stop(); }

  static v1::GenerateRequest Request(int count, uint64_t seed = 7) {
    v1::GenerateRequest request;
    request.set_class_id(3);
    request.set_count(count);
    request.set_seed(seed);
    return request;
  }

  // Drives an async transport until the call ends, completing each write.
  static void Drain(FakeTransport& transport, GenerateCall& call) {
    while (transport.AwaitWriteOrEnd() && !transport.ended().has_value()) {
      transport.CompleteWrite(call, true);
    }
  }

  std::unique_ptr<ServerMetrics> metrics_;
  std::unique_ptr<ModelRegistry> registry_;
  std::unique_ptr<BatchScheduler> scheduler_;
  std::unique_ptr<CallAdmission> admission_;
  ServingDependencies deps_;
};

TEST_F(GenerateCallTest, WritesEveryMotionInOrderOneAtATimeAndEndsOk) {
  FakeTransport transport(/*sync=*/false);
  auto call =
      GenerateCall::Create(deps_, kGrpcProtocol, "Generate", &transport);
  call->Start(Request(11), absl::InfiniteFuture());
  EXPECT_EQ(admission_->active(), 1);
  Drain(transport, *call);
  ASSERT_TRUE(transport.ended().has_value());
  EXPECT_TRUE(transport.ended()->ok()) << *transport.ended();
  std::vector<int64_t> expected;
  for (int i = 0; i < 11; ++i) expected.push_back(i);
  EXPECT_EQ(transport.indices(), expected);
  EXPECT_EQ(call->final_code(), absl::StatusCode::kOk);
  call->Done();
  call->Done();  // later calls do nothing
  EXPECT_EQ(admission_->active(), 0);
}

TEST_F(GenerateCallTest, ASynchronousTransportGetsEveryMotionWithoutRecursion) {
  FakeTransport transport(/*sync=*/true);
  auto call = GenerateCall::Create(deps_, kHttpProtocol, "Export", &transport);
  call->Start(Request(200), absl::InfiniteFuture());
  ASSERT_TRUE(transport.AwaitEnd());
  EXPECT_TRUE(transport.ended()->ok());
  ASSERT_EQ(transport.indices().size(), 200u);
  for (int i = 0; i < 200; ++i) EXPECT_EQ(transport.indices()[i], i);
  call->Done();
  EXPECT_EQ(admission_->active(), 0);
}

TEST_F(GenerateCallTest, AMotionLimitGivesTheRequestsFirstMotions) {
  FakeTransport all(/*sync=*/true);
  FakeTransport first(/*sync=*/true);
  auto full = GenerateCall::Create(deps_, kHttpProtocol, "Export", &all);
  auto limited = GenerateCall::Create(deps_, kHttpProtocol, "Export", &first);
  full->Start(Request(9), absl::InfiniteFuture());
  limited->Start(Request(9), absl::InfiniteFuture(), /*motion_limit=*/3);
  ASSERT_TRUE(all.AwaitEnd());
  ASSERT_TRUE(first.AwaitEnd());
  EXPECT_EQ(first.indices(), (std::vector<int64_t>{0, 1, 2}));
  EXPECT_EQ(limited->request().count, 3);
  EXPECT_EQ(full->request().seed, limited->request().seed);
  full->Done();
  limited->Done();
}

TEST_F(GenerateCallTest, RefusalsEndThroughFinishWithTheirCodes) {
  {
    FakeTransport transport(false);
    auto call =
        GenerateCall::Create(deps_, kGrpcProtocol, "Generate", &transport);
    call->Start(Request(0), absl::InfiniteFuture());
    ASSERT_TRUE(transport.ended().has_value());
    EXPECT_EQ(transport.ended()->code(), absl::StatusCode::kInvalidArgument);
    EXPECT_TRUE(transport.indices().empty());
    call->Done();
  }
  {
    v1::GenerateRequest request = Request(2);
    request.set_model("nope");
    FakeTransport transport(false);
    auto call =
        GenerateCall::Create(deps_, kGrpcProtocol, "Generate", &transport);
    call->Start(request, absl::InfiniteFuture());
    ASSERT_TRUE(transport.ended().has_value());
    EXPECT_EQ(transport.ended()->code(), absl::StatusCode::kNotFound);
    call->Done();
  }
  EXPECT_EQ(admission_->active(), 0);
  admission_->StartDraining();
  FakeTransport transport(false);
  auto call =
      GenerateCall::Create(deps_, kGrpcProtocol, "Generate", &transport);
  call->Start(Request(2), absl::InfiniteFuture());
  ASSERT_TRUE(transport.ended().has_value());
  EXPECT_EQ(*transport.ended(), CallAdmission::DrainingError());
  call->Done();
  EXPECT_EQ(admission_->active(), 0);  // a refused admission holds nothing
}

TEST_F(GenerateCallTest, AClientThatLeavesEndsTheCallCancelledAndFreesItsWork) {
  FakeTransport transport(/*sync=*/false);
  auto call =
      GenerateCall::Create(deps_, kGrpcProtocol, "Generate", &transport);
  call->Start(Request(64), absl::InfiniteFuture());
  ASSERT_TRUE(transport.AwaitWriteOrEnd());
  ASSERT_TRUE(transport.CompleteWrite(*call, true));
  ASSERT_TRUE(transport.AwaitWriteOrEnd());
  // The client leaves with a write in flight: the call waits for it, then
  // finishes CANCELLED.
  call->ClientCancelled(absl::StatusCode::kCancelled);
  EXPECT_FALSE(transport.ended().has_value());
  ASSERT_TRUE(transport.CompleteWrite(*call, false));
  ASSERT_TRUE(transport.AwaitEnd());
  EXPECT_EQ(transport.ended()->code(), absl::StatusCode::kCancelled);
  EXPECT_LT(transport.indices().size(), 64u);
  call->Done();
  EXPECT_EQ(call->final_code(), absl::StatusCode::kCancelled);
  EXPECT_EQ(admission_->active(), 0);
}

}  // namespace
}  // namespace mugl::server
