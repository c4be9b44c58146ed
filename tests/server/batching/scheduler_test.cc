#include "server/batching/scheduler.h"

#include <prometheus/registry.h>

#include <memory>
#include <optional>
#include <vector>

#include "absl/strings/match.h"
#include "absl/synchronization/mutex.h"
#include "absl/synchronization/notification.h"
#include "absl/time/clock.h"
#include "gtest/gtest.h"
#include "tests/server/test_models.h"

namespace mugl::server {
namespace {

using mugl::testing::ExpectSameMotion;
using mugl::testing::LoadRandomModel;

// Collects what the scheduler delivers for one job.
class RecordingSink : public MotionSink {
 public:
  explicit RecordingSink(int expected) : expected_(expected) {}

  void OnMotions(std::vector<Motion> motions) override {
    absl::MutexLock lock(&mu_);
    EXPECT_FALSE(failure_.has_value()) << "motions after a failure";
    deliveries_.push_back(static_cast<int>(motions.size()));
    for (Motion& m : motions) motions_.push_back(std::move(m));
  }
  void OnGenerationFailed(const absl::Status& status) override {
    absl::MutexLock lock(&mu_);
    EXPECT_FALSE(failure_.has_value()) << "failed twice";
    failure_ = status;
  }
  void OnStalled(const absl::Status& status) override {
    absl::MutexLock lock(&mu_);
    EXPECT_FALSE(failure_.has_value()) << "stalled after a failure";
    failure_ = status;
    stalled_ = true;
  }

  // Waits until at least `n` motions or a failure arrived.
  bool WaitFor(int n, absl::Duration timeout = absl::Seconds(30)) {
    absl::MutexLock lock(&mu_);
    auto done = [this, n]() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
      return failure_.has_value() || static_cast<int>(motions_.size()) >= n;
    };
    return mu_.AwaitWithTimeout(absl::Condition(&done), timeout);
  }
  bool stalled() {
    absl::MutexLock lock(&mu_);
    return stalled_;
  }

  // Waits until every motion or a failure arrived; false on timeout.
  bool Wait(absl::Duration timeout = absl::Seconds(30)) {
    absl::MutexLock lock(&mu_);
    auto done = [this]() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
      return failure_.has_value() ||
             static_cast<int>(motions_.size()) >= expected_;
    };
    return mu_.AwaitWithTimeout(absl::Condition(&done), timeout);
  }

  std::vector<Motion> motions() {
    absl::MutexLock lock(&mu_);
    return motions_;
  }
  std::vector<int> deliveries() {
    absl::MutexLock lock(&mu_);
    return deliveries_;
  }
  std::optional<absl::Status> failure() {
    absl::MutexLock lock(&mu_);
    return failure_;
  }
  bool touched() {
    absl::MutexLock lock(&mu_);
    return !motions_.empty() || failure_.has_value();
  }

 private:
  const int expected_;
  absl::Mutex mu_;
  std::vector<Motion> motions_ ABSL_GUARDED_BY(mu_);
  std::vector<int> deliveries_ ABSL_GUARDED_BY(mu_);
  std::optional<absl::Status> failure_ ABSL_GUARDED_BY(mu_);
  bool stalled_ ABSL_GUARDED_BY(mu_) = false;
};

class SchedulerTest : public mugl::testing::TwoModelsTest {
 protected:
  static GenerationJobSpec Job(std::shared_ptr<const LoadedModel> model,
                               int class_id, uint64_t seed, int count,
                               std::shared_ptr<MotionSink> sink) {
    GenerationJobSpec spec;
    spec.model = std::move(model);
    spec.request.class_id = class_id;
    spec.request.viewpoint = static_cast<int>(seed % 3);
    spec.request.seed = seed;
    spec.request.count = count;
    spec.request.options.include_rotations = true;
    spec.sink = std::move(sink);
    return spec;
  }

  // What the generator alone gives for `spec`.
  static std::vector<Motion> Expected(const GenerationJobSpec& spec) {
    absl::StatusOr<std::vector<Motion>> motions =
        spec.model->generator->GenerateRequest(
            spec.request.class_id, spec.request.seed, spec.request.count, spec.request.viewpoint, spec.request.options);
    EXPECT_TRUE(motions.ok()) << motions.status();
    return motions.ok() ? *motions : std::vector<Motion>();
  }
};

// Reads a metric's value from the registry (histograms: sample count).
double MetricValue(const ServerMetrics& metrics, const std::string& name) {
  for (const prometheus::MetricFamily& family : metrics.registry()->Collect()) {
    if (family.name != name || family.metric.empty()) continue;
    const prometheus::ClientMetric& m = family.metric.front();
    switch (family.type) {
      case prometheus::MetricType::Histogram:
        return static_cast<double>(m.histogram.sample_count);
      case prometheus::MetricType::Counter:
        return m.counter.value;
      case prometheus::MetricType::Gauge:
        return m.gauge.value;
      default:
        return -1;
    }
  }
  return -1;
}

double HistogramSum(const ServerMetrics& metrics, const std::string& name) {
  for (const prometheus::MetricFamily& family : metrics.registry()->Collect()) {
    if (family.name == name && !family.metric.empty()) {
      return family.metric.front().histogram.sample_sum;
    }
  }
  return -1;
}

TEST_F(SchedulerTest, SplitAndMixedBatchesGiveTheGeneratorsMotions) {
  SchedulerOptions options;
  options.max_batch_size = 5;
  options.max_batch_delay = absl::Milliseconds(1);
  BatchScheduler scheduler(options, nullptr);
  std::vector<GenerationJobSpec> specs;
  std::vector<std::shared_ptr<RecordingSink>> sinks;
  const int counts[] = {12, 1, 3, 7};
  for (int j = 0; j < 4; ++j) {
    sinks.push_back(std::make_shared<RecordingSink>(counts[j]));
    specs.push_back(Job(model_a(), 19 + j * 30, 100 + j, counts[j], sinks[j]));
    specs.back().request.options.upsample = j == 2;
    specs.back().request.options.frame =
        j == 3 ? CoordinateFrame::kYUpCentered : CoordinateFrame::kCamera;
  }
  for (const GenerationJobSpec& spec : specs) {
    ASSERT_TRUE(scheduler.Enqueue(spec).ok());
  }
  for (int j = 0; j < 4; ++j) {
    ASSERT_TRUE(sinks[j]->Wait());
    ASSERT_FALSE(sinks[j]->failure().has_value()) << *sinks[j]->failure();
    const std::vector<Motion> got = sinks[j]->motions();
    const std::vector<Motion> want = Expected(specs[j]);
    ASSERT_EQ(got.size(), want.size());
    for (size_t i = 0; i < got.size(); ++i) {
      EXPECT_EQ(got[i].index, static_cast<int64_t>(i));
      ExpectSameMotion(got[i], want[i]);
    }
    for (int n : sinks[j]->deliveries()) EXPECT_LE(n, 5);
  }
  // The 12-motion job needed at least three batches of at most 5.
  EXPECT_GE(sinks[0]->deliveries().size(), 3u);
  EXPECT_EQ(scheduler.queued_motions(), 0);
}

TEST_F(SchedulerTest, BatchesHoldOneModelEach) {
  SchedulerOptions options;
  options.max_batch_size = 64;
  options.max_batch_delay = absl::Milliseconds(50);
  ServerMetrics metrics(64);
  BatchScheduler scheduler(options, &metrics);
  std::vector<GenerationJobSpec> specs;
  std::vector<std::shared_ptr<RecordingSink>> sinks;
  for (int j = 0; j < 6; ++j) {
    sinks.push_back(std::make_shared<RecordingSink>(2));
    specs.push_back(
        Job(j % 2 == 0 ? model_a() : model_b(), 5, 200 + j, 2, sinks[j]));
    ASSERT_TRUE(scheduler.Enqueue(specs.back()).ok());
  }
  for (int j = 0; j < 6; ++j) {
    ASSERT_TRUE(sinks[j]->Wait());
    const std::vector<Motion> got = sinks[j]->motions();
    const std::vector<Motion> want = Expected(specs[j]);  // its own model
    ASSERT_EQ(got.size(), 2u);
    for (size_t i = 0; i < 2; ++i) ExpectSameMotion(got[i], want[i]);
  }
  // Two models: at least two model calls, and none over 6 motions.
  EXPECT_GE(MetricValue(metrics, "mugl_model_call_duration_seconds"), 2);
  EXPECT_EQ(HistogramSum(metrics, "mugl_batch_size"), 12);
  EXPECT_EQ(MetricValue(metrics, "mugl_motions_generated_total"), 12);
}

TEST_F(SchedulerTest, WorkFromManyJobsIsBatchedTogether) {
  // Untimed: a process's first model call pays for warm-up (buffers, thread
  // pools), several times the bound below under ThreadSanitizer.
  Expected(Job(model_a(), 0, 299, 32, nullptr));
  SchedulerOptions options;
  options.max_batch_size = 32;
  options.max_batch_delay = absl::Milliseconds(500);
  ServerMetrics metrics(32);
  BatchScheduler scheduler(options, &metrics);
  std::vector<std::shared_ptr<RecordingSink>> sinks;
  for (int j = 0; j < 8; ++j) {
    sinks.push_back(std::make_shared<RecordingSink>(4));
    ASSERT_TRUE(
        scheduler.Enqueue(Job(model_a(), j, 300 + j, 4, sinks[j])).ok());
  }
  // 32 motions fill one batch: it runs at once, without waiting 500 ms.
  const absl::Time start = absl::Now();
  for (auto& sink : sinks) ASSERT_TRUE(sink->Wait());
  EXPECT_LT(absl::Now() - start, absl::Milliseconds(450));
  EXPECT_EQ(MetricValue(metrics, "mugl_model_call_duration_seconds"), 1);
  EXPECT_EQ(HistogramSum(metrics, "mugl_batch_size"), 32);
  EXPECT_EQ(MetricValue(metrics, "mugl_queue_wait_seconds"), 32);
}

TEST_F(SchedulerTest, APartialBatchWaitsAtMostTheDelay) {
  SchedulerOptions options;
  options.max_batch_size = 64;
  options.max_batch_delay = absl::Milliseconds(100);
  BatchScheduler scheduler(options, nullptr);
  auto sink = std::make_shared<RecordingSink>(1);
  const absl::Time start = absl::Now();
  ASSERT_TRUE(scheduler.Enqueue(Job(model_a(), 1, 1, 1, sink)).ok());
  ASSERT_TRUE(sink->Wait());
  const absl::Duration took = absl::Now() - start;
  EXPECT_GE(took, absl::Milliseconds(95));
  EXPECT_LT(took, absl::Seconds(5));
}

TEST_F(SchedulerTest, QueueBoundIsEnforcedAtAndPastTheEdge) {
  SchedulerOptions options;
  options.max_batch_size = 64;
  options.max_batch_delay = absl::Seconds(60);  // nothing leaves the queue
  options.max_queued_motions = 10;
  ServerMetrics metrics(64);
  BatchScheduler scheduler(options, &metrics);
  auto first = std::make_shared<RecordingSink>(8);
  absl::StatusOr<JobId> a = scheduler.Enqueue(Job(model_a(), 1, 1, 8, first));
  ASSERT_TRUE(a.ok());
  auto refused = std::make_shared<RecordingSink>(3);
  const absl::Time start = absl::Now();
  absl::StatusOr<JobId> b = scheduler.Enqueue(Job(model_a(), 1, 2, 3, refused));
  EXPECT_EQ(b.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_LT(absl::Now() - start, absl::Milliseconds(100));
  auto fits = std::make_shared<RecordingSink>(2);
  absl::StatusOr<JobId> c = scheduler.Enqueue(Job(model_a(), 1, 3, 2, fits));
  EXPECT_TRUE(c.ok());  // exactly 10
  EXPECT_EQ(scheduler.queued_motions(), 10);
  EXPECT_EQ(MetricValue(metrics, "mugl_queued_motions"), 10);
  EXPECT_EQ(scheduler.Enqueue(Job(model_a(), 1, 4, 1, refused)).status().code(),
            absl::StatusCode::kResourceExhausted);
  // Cancelling frees the space.
  EXPECT_TRUE(scheduler.Cancel(*a));
  EXPECT_EQ(scheduler.queued_motions(), 2);
  EXPECT_TRUE(scheduler.Enqueue(Job(model_a(), 1, 5, 8, refused)).ok());
  scheduler.Stop();
  EXPECT_FALSE(first->touched());  // cancelled: never told
}

TEST_F(SchedulerTest, CancelDropsQueuedWork) {
  SchedulerOptions options;
  options.max_batch_delay = absl::Seconds(60);
  BatchScheduler scheduler(options, nullptr);
  auto sink = std::make_shared<RecordingSink>(4);
  absl::StatusOr<JobId> id = scheduler.Enqueue(Job(model_a(), 2, 9, 4, sink));
  ASSERT_TRUE(id.ok());
  EXPECT_TRUE(scheduler.Cancel(*id));
  EXPECT_FALSE(scheduler.Cancel(*id));
  EXPECT_FALSE(scheduler.Cancel(12345));
  EXPECT_EQ(scheduler.queued_motions(), 0);
  absl::SleepFor(absl::Milliseconds(50));
  EXPECT_FALSE(sink->touched());
}

TEST_F(SchedulerTest, CancelMidJobStopsGeneration) {
  SchedulerOptions options;
  options.max_batch_size = 1;  // one motion per model call
  options.max_batch_delay = absl::ZeroDuration();
  ServerMetrics metrics(1);
  BatchScheduler scheduler(options, &metrics);
  auto sink = std::make_shared<RecordingSink>(1);
  GenerationJobSpec spec = Job(model_a(), 2, 9, 200, sink);
  spec.request.options.upsample = true;
  absl::StatusOr<JobId> id = scheduler.Enqueue(spec);
  ASSERT_TRUE(id.ok());
  ASSERT_TRUE(sink->Wait());  // the first motion
  EXPECT_TRUE(scheduler.Cancel(*id));
  const double generated_at_cancel =
      MetricValue(metrics, "mugl_motions_generated_total");
  absl::SleepFor(absl::Milliseconds(100));
  const double generated = MetricValue(metrics, "mugl_motions_generated_total");
  EXPECT_LE(generated, generated_at_cancel + 1);  // at most the running one
  EXPECT_LT(generated, 200);
  EXPECT_EQ(scheduler.queued_motions(), 0);
  EXPECT_LT(sink->motions().size(), 200u);
  EXPECT_FALSE(sink->failure().has_value());
}

TEST_F(SchedulerTest, ExpiredDeadlineDropsQueuedWork) {
  SchedulerOptions options;
  options.max_batch_delay = absl::Seconds(60);
  BatchScheduler scheduler(options, nullptr);
  auto sink = std::make_shared<RecordingSink>(3);
  GenerationJobSpec spec = Job(model_a(), 2, 9, 3, sink);
  spec.deadline = absl::Now() + absl::Milliseconds(50);
  ASSERT_TRUE(scheduler.Enqueue(spec).ok());
  ASSERT_TRUE(sink->Wait(absl::Seconds(5)));
  ASSERT_TRUE(sink->failure().has_value());
  EXPECT_EQ(sink->failure()->code(), absl::StatusCode::kDeadlineExceeded);
  EXPECT_TRUE(sink->motions().empty());
  EXPECT_EQ(scheduler.queued_motions(), 0);
}

TEST_F(SchedulerTest, StopFailsQueuedJobsAndRefusesNewOnes) {
  SchedulerOptions options;
  options.max_batch_delay = absl::Seconds(60);
  BatchScheduler scheduler(options, nullptr);
  auto sink = std::make_shared<RecordingSink>(3);
  ASSERT_TRUE(scheduler.Enqueue(Job(model_a(), 2, 9, 3, sink)).ok());
  scheduler.Stop();
  ASSERT_TRUE(sink->failure().has_value());
  EXPECT_EQ(sink->failure()->code(), absl::StatusCode::kUnavailable);
  auto late = std::make_shared<RecordingSink>(1);
  EXPECT_EQ(scheduler.Enqueue(Job(model_a(), 2, 9, 1, late)).status().code(),
            absl::StatusCode::kUnavailable);
  EXPECT_FALSE(late->touched());
}

TEST_F(SchedulerTest, FlowControlledJobsAreGeneratedAWindowAhead) {
  SchedulerOptions options;
  options.max_batch_size = 64;
  options.max_batch_delay = absl::ZeroDuration();
  options.max_motions_ahead_per_call = 4;
  ServerMetrics metrics(64);
  BatchScheduler scheduler(options, &metrics);
  auto sink = std::make_shared<RecordingSink>(20);
  GenerationJobSpec spec = Job(model_a(), 3, 21, 20, sink);
  spec.flow_controlled = true;
  absl::StatusOr<JobId> id = scheduler.Enqueue(spec);
  ASSERT_TRUE(id.ok());
  ASSERT_TRUE(sink->WaitFor(4));
  absl::SleepFor(absl::Milliseconds(100));
  // Nothing consumed: four motions generated, the rest waits.
  EXPECT_EQ(sink->motions().size(), 4u);
  EXPECT_EQ(scheduler.queued_motions(), 16);
  EXPECT_EQ(scheduler.outstanding_motions(), 20);
  EXPECT_EQ(MetricValue(metrics, "mugl_outstanding_motions"), 20);
  scheduler.Consumed(*id, 3);
  ASSERT_TRUE(sink->WaitFor(7));
  absl::SleepFor(absl::Milliseconds(100));
  EXPECT_EQ(sink->motions().size(), 7u);
  EXPECT_EQ(scheduler.outstanding_motions(), 17);
  // Consuming as they come gets all of them, identical to the generator's.
  for (int consumed = 3; consumed < 20;) {
    const int have = static_cast<int>(sink->motions().size());
    if (have > consumed) {
      scheduler.Consumed(*id, have - consumed);
      consumed = have;
    }
    if (consumed < 20) {
      ASSERT_TRUE(sink->WaitFor(consumed + 1));
    }
  }
  const std::vector<Motion> expected = Expected(spec);
  const std::vector<Motion> got = sink->motions();
  ASSERT_EQ(got.size(), expected.size());
  for (size_t i = 0; i < got.size(); ++i) ExpectSameMotion(got[i], expected[i]);
  // All consumed: forgotten, its share of the limit free.
  EXPECT_EQ(scheduler.outstanding_motions(), 0);
  EXPECT_FALSE(scheduler.Cancel(*id));
  EXPECT_FALSE(sink->failure().has_value());
}

TEST_F(SchedulerTest, UnconsumedMotionsCountAgainstTheQueueLimit) {
  SchedulerOptions options;
  options.max_batch_delay = absl::ZeroDuration();
  options.max_queued_motions = 10;
  options.max_motions_ahead_per_call = 8;
  BatchScheduler scheduler(options, nullptr);
  auto slow = std::make_shared<RecordingSink>(8);
  GenerationJobSpec spec = Job(model_a(), 1, 5, 8, slow);
  spec.flow_controlled = true;
  absl::StatusOr<JobId> id = scheduler.Enqueue(spec);
  ASSERT_TRUE(id.ok());
  ASSERT_TRUE(slow->Wait());  // all 8 generated, none consumed
  EXPECT_EQ(scheduler.queued_motions(), 0);
  auto other = std::make_shared<RecordingSink>(3);
  EXPECT_EQ(scheduler.Enqueue(Job(model_a(), 1, 6, 3, other)).status().code(),
            absl::StatusCode::kResourceExhausted);
  scheduler.Consumed(*id, 5);
  EXPECT_EQ(scheduler.outstanding_motions(), 3);
  EXPECT_TRUE(scheduler.Enqueue(Job(model_a(), 1, 6, 3, other)).ok());
  ASSERT_TRUE(other->Wait());
  // A job without flow control is consumed once its sink has returned: just
  // after Wait() sees the motions, on the delivery thread.
  const absl::Time deadline = absl::Now() + absl::Seconds(30);
  while (scheduler.outstanding_motions() != 3 && absl::Now() < deadline) {
    absl::SleepFor(absl::Milliseconds(1));
  }
  EXPECT_EQ(scheduler.outstanding_motions(), 3);
  // The sink ends the call: its last motions' share is freed too.
  EXPECT_TRUE(scheduler.Cancel(*id));
  EXPECT_EQ(scheduler.outstanding_motions(), 0);
}

TEST_F(SchedulerTest, AStalledJobIsDroppedAndDoesNotHoldUpOthers) {
  SchedulerOptions options;
  options.max_batch_delay = absl::ZeroDuration();
  options.max_motions_ahead_per_call = 2;
  options.stall_timeout = absl::Seconds(2);
  BatchScheduler scheduler(options, nullptr);
  auto stuck = std::make_shared<RecordingSink>(50);
  GenerationJobSpec spec = Job(model_a(), 1, 7, 50, stuck);
  spec.flow_controlled = true;
  ASSERT_TRUE(scheduler.Enqueue(spec).ok());
  ASSERT_TRUE(stuck->WaitFor(2));
  // A later job is served while the stuck one waits at the head, long
  // before the stuck one is dropped.
  auto fresh = std::make_shared<RecordingSink>(3);
  ASSERT_TRUE(scheduler.Enqueue(Job(model_a(), 2, 8, 3, fresh)).ok());
  ASSERT_TRUE(fresh->Wait());
  EXPECT_FALSE(fresh->failure().has_value());
  EXPECT_FALSE(stuck->stalled());
  // The stuck one is dropped after the stall timeout.
  ASSERT_TRUE(stuck->Wait(absl::Seconds(10)));
  EXPECT_TRUE(stuck->stalled());
  ASSERT_TRUE(stuck->failure().has_value());
  EXPECT_EQ(stuck->failure()->code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(stuck->motions().size(), 2u);
  EXPECT_EQ(scheduler.outstanding_motions(), 0);
  EXPECT_EQ(scheduler.queued_motions(), 0);
}

// A model call for SchedulerOptions::model_call: the real generator, except
// that batch number `gated_batch` (counting from 1) waits for Open() first,
// and batch number `failing_batch` waits for AllowFailure(), then fails
// (each wait at most 30 s, so that a failed test cannot hang). Thread-safe;
// shared by the scheduler's copy.
class FakeModel {
 public:
  FakeModel(int failing_batch, int gated_batch)
      : failing_batch_(failing_batch), gated_batch_(gated_batch) {}

  static ModelCall CallOf(std::shared_ptr<FakeModel> fake) {
    return
        [fake](const LoadedModel& model, absl::Span<const MotionSpec> specs) {
          return fake->Run(model, specs);
        };
  }

  // Waits until the gated batch has started; false on timeout.
  bool WaitUntilGated() {
    return gated_.WaitForNotificationWithTimeout(absl::Seconds(30));
  }
  void Open() { open_.Notify(); }
  void AllowFailure() { failure_allowed_.Notify(); }

  std::vector<int> batch_sizes() {
    absl::MutexLock lock(&mu_);
    return batch_sizes_;
  }

 private:
  absl::StatusOr<std::vector<Motion>> Run(const LoadedModel& model,
                                          absl::Span<const MotionSpec> specs) {
    int batch;
    {
      absl::MutexLock lock(&mu_);
      batch_sizes_.push_back(static_cast<int>(specs.size()));
      batch = static_cast<int>(batch_sizes_.size());
    }
    if (batch == gated_batch_) {
      gated_.Notify();
      open_.WaitForNotificationWithTimeout(absl::Seconds(30));
    }
    if (batch == failing_batch_) {
      failure_allowed_.WaitForNotificationWithTimeout(absl::Seconds(30));
      return absl::InternalError("injected fault");
    }
    return model.generator->Generate(specs);
  }

  const int failing_batch_;
  const int gated_batch_;
  absl::Notification gated_;
  absl::Notification open_;
  absl::Notification failure_allowed_;
  absl::Mutex mu_;
  std::vector<int> batch_sizes_ ABSL_GUARDED_BY(mu_);
};

// Waits (at most 30 s) for the scheduler to hold no motion: non-flow-
// controlled jobs are consumed on the delivery thread just after their
// sink returned.
bool AwaitNothingOutstanding(const BatchScheduler& scheduler) {
  const absl::Time deadline = absl::Now() + absl::Seconds(30);
  while (scheduler.outstanding_motions() != 0) {
    if (absl::Now() >= deadline) return false;
    absl::SleepFor(absl::Milliseconds(1));
  }
  return true;
}

TEST_F(SchedulerTest, AFailedModelCallFailsOnlyTheJobsOfItsBatch) {
  // Batches of 4, run in turn: 1 `earlier`; 2 `split`[0, 4) (held until
  // every later job is queued); 3 `split`[4, 6) and `failed`[0, 2), which
  // fails; 4 `other_model`; 5 and 6 `later`.
  auto fake = std::make_shared<FakeModel>(/*failing_batch=*/3,
                                          /*gated_batch=*/2);
  SchedulerOptions options;
  options.max_batch_size = 4;
  options.max_batch_delay = absl::ZeroDuration();
  options.max_queued_motions = 16;
  options.model_call = FakeModel::CallOf(fake);
  ServerMetrics metrics(4);
  BatchScheduler scheduler(options, &metrics);

  auto earlier = std::make_shared<RecordingSink>(2);
  const GenerationJobSpec earlier_spec = Job(model_a(), 1, 501, 2, earlier);
  ASSERT_TRUE(scheduler.Enqueue(earlier_spec).ok());
  ASSERT_TRUE(earlier->Wait());
  ASSERT_TRUE(AwaitNothingOutstanding(scheduler));

  auto split = std::make_shared<RecordingSink>(6);
  auto failed = std::make_shared<RecordingSink>(3);
  auto other_model = std::make_shared<RecordingSink>(2);
  auto later = std::make_shared<RecordingSink>(5);
  const GenerationJobSpec other_spec = Job(model_b(), 3, 504, 2, other_model);
  const GenerationJobSpec later_spec = Job(model_a(), 4, 505, 5, later);
  EXPECT_TRUE(scheduler.Enqueue(Job(model_a(), 2, 502, 6, split)).ok());
  const bool gated = fake->WaitUntilGated();
  EXPECT_TRUE(gated);
  EXPECT_TRUE(scheduler.Enqueue(Job(model_a(), 2, 503, 3, failed)).ok());
  EXPECT_TRUE(scheduler.Enqueue(other_spec).ok());
  EXPECT_TRUE(scheduler.Enqueue(later_spec).ok());
  EXPECT_EQ(scheduler.outstanding_motions(), 16);  // the limit, exactly
  fake->Open();
  ASSERT_TRUE(gated);
  // Once batch 2 is delivered, batch 3 may fail. (A failure drops the job
  // at once: motions of an earlier batch still on their way to the sink
  // would be discarded with it.)
  EXPECT_TRUE(split->WaitFor(4));
  fake->AllowFailure();

  // The jobs of the failed batch: one INTERNAL each, after what they had.
  for (RecordingSink* sink : {split.get(), failed.get()}) {
    ASSERT_TRUE(sink->Wait());
    ASSERT_TRUE(sink->failure().has_value());
    EXPECT_EQ(sink->failure()->code(), absl::StatusCode::kInternal);
    EXPECT_TRUE(absl::StartsWith(sink->failure()->message(),
                                 "the model failed: injected fault"))
        << *sink->failure();
  }
  EXPECT_EQ(split->deliveries(), std::vector<int>{4});
  EXPECT_TRUE(failed->motions().empty());
  // Every other job in full, the generator's own motions.
  for (const auto& [sink, spec] : {std::pair{earlier.get(), &earlier_spec},
                                   std::pair{other_model.get(), &other_spec},
                                   std::pair{later.get(), &later_spec}}) {
    ASSERT_TRUE(sink->Wait());
    EXPECT_FALSE(sink->failure().has_value()) << *sink->failure();
    const std::vector<Motion> got = sink->motions();
    const std::vector<Motion> want = Expected(*spec);
    ASSERT_EQ(got.size(), want.size());
    for (size_t i = 0; i < got.size(); ++i) ExpectSameMotion(got[i], want[i]);
  }
  // The failed jobs' shares are free: the whole limit fits again.
  ASSERT_TRUE(AwaitNothingOutstanding(scheduler));
  EXPECT_EQ(scheduler.queued_motions(), 0);
  auto refill = std::make_shared<RecordingSink>(16);
  ASSERT_TRUE(scheduler.Enqueue(Job(model_a(), 6, 506, 16, refill)).ok());
  ASSERT_TRUE(refill->Wait());
  EXPECT_FALSE(refill->failure().has_value());
  scheduler.Stop();  // every delivery made: nothing more reached the failed

  EXPECT_EQ(split->motions().size(), 4u);
  EXPECT_EQ(failed->motions().size(), 0u);
  const std::vector<int> sizes = fake->batch_sizes();
  ASSERT_GE(sizes.size(), 6u);
  EXPECT_EQ(std::vector<int>(sizes.begin(), sizes.begin() + 6),
            (std::vector<int>{2, 4, 4, 2, 4, 1}));
  // The failed batch generated nothing.
  EXPECT_EQ(MetricValue(metrics, "mugl_motions_generated_total"),
            2 + 4 + 2 + 5 + 16);
}

TEST_F(SchedulerTest, AJobCancelledDuringAFailingModelCallIsNotTold) {
  auto fake = std::make_shared<FakeModel>(/*failing_batch=*/1,
                                          /*gated_batch=*/1);
  SchedulerOptions options;
  // Both jobs in one batch, whatever the timing: the batch fires only when
  // it is full (2 + 2 motions), long before the delay could pass.
  options.max_batch_size = 4;
  options.max_batch_delay = absl::Seconds(60);
  options.model_call = FakeModel::CallOf(fake);
  BatchScheduler scheduler(options, nullptr);
  auto cancelled = std::make_shared<RecordingSink>(2);
  auto told = std::make_shared<RecordingSink>(2);
  absl::StatusOr<JobId> cancelled_id =
      scheduler.Enqueue(Job(model_a(), 1, 601, 2, cancelled));
  EXPECT_TRUE(cancelled_id.ok());
  EXPECT_TRUE(scheduler.Enqueue(Job(model_a(), 1, 602, 2, told)).ok());
  const bool gated = fake->WaitUntilGated();  // both in the batch
  EXPECT_TRUE(gated);
  if (cancelled_id.ok()) {
    EXPECT_TRUE(scheduler.Cancel(*cancelled_id));
  }
  fake->Open();
  fake->AllowFailure();
  ASSERT_TRUE(gated);
  ASSERT_TRUE(told->Wait());
  ASSERT_TRUE(told->failure().has_value());
  EXPECT_EQ(told->failure()->code(), absl::StatusCode::kInternal);
  scheduler.Stop();
  EXPECT_FALSE(cancelled->touched());
  EXPECT_EQ(scheduler.outstanding_motions(), 0);
  EXPECT_EQ(fake->batch_sizes(), std::vector<int>{4});
}

TEST_F(SchedulerTest, MalformedJobsAreRefused) {
  BatchScheduler scheduler(SchedulerOptions{}, nullptr);
  auto sink = std::make_shared<RecordingSink>(1);
  EXPECT_EQ(scheduler.Enqueue(Job(model_a(), 0, 1, 0, sink)).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(scheduler.Enqueue(Job(nullptr, 0, 1, 1, sink)).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(scheduler.Enqueue(Job(model_a(), 0, 1, 1, nullptr)).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace mugl::server
