// JobQueue on its own, with a fake clock (every call is given `now`): the
// admission limit, FIFO batches of one model, flow-control windows,
// deadlines, stalls, dropping jobs at each stage, share groups, and the
// drain on stop, with the counters after each.
#include "server/batching/job_queue.h"

#include <cstdint>
#include <memory>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/match.h"
#include "absl/time/time.h"
#include "gtest/gtest.h"
#include "tests/server/test_models.h"

namespace mugl::server {
namespace {

using mugl::testing::LoadRandomModel;

const absl::Time kStart = absl::FromUnixSeconds(1'000'000);

class JobQueueTest : public mugl::testing::TwoModelsTest {
 protected:
  static JobQueue::Limits Limits() {
    JobQueue::Limits limits;
    limits.max_batch_size = 4;
    limits.max_queued_motions = 10;
    limits.max_motions_ahead_per_call = 3;
    limits.stall_timeout = absl::Seconds(10);
    return limits;
  }

  // A job of `count` motions of `model`, enqueued at `now`. The queue never
  // calls sinks, so it has none.
  static std::shared_ptr<QueuedJob> NewJob(
      std::shared_ptr<const LoadedModel> model, int count,
      absl::Time now = kStart, bool flow_controlled = false,
      absl::Time deadline = absl::InfiniteFuture(), uint64_t share_group = 0) {
    GenerationJobSpec spec;
    spec.share_group = share_group;
    spec.model = std::move(model);
    spec.request.count = count;
    spec.flow_controlled = flow_controlled;
    spec.deadline = deadline;
    return std::make_shared<QueuedJob>(std::move(spec), now);
  }

  // Adds `job`, failing the test if it is refused.
  static std::shared_ptr<QueuedJob> Added(JobQueue& queue,
                                          std::shared_ptr<QueuedJob> job) {
    absl::StatusOr<JobId> id = queue.Add(job);
    EXPECT_TRUE(id.ok()) << id.status();
    if (id.ok()) {
      EXPECT_EQ(*id, job->id);
    }
    return job;
  }
};

// What one slice should be.
void ExpectSlice(const BatchSlice& slice, const QueuedJob& job, int first,
                 int count) {
  EXPECT_EQ(slice.job.get(), &job);
  EXPECT_EQ(slice.first, first);
  EXPECT_EQ(slice.count, count);
}

// A call of several jobs in one share group (a timeline's candidates) gets
// one call's share of each batch while another call waits; alone, it fills
// the batch; jobs of no group are each their own.
TEST_F(JobQueueTest, ShareGroupsGetEqualSharesOfABatchThenItFillsUp) {
  JobQueue::Limits limits = Limits();  // batches of 4
  limits.max_queued_motions = 100;
  JobQueue queue(limits);
  auto grouped = [&](int count) {
    return Added(queue, NewJob(model_a(), count, kStart, false,
                               absl::InfiniteFuture(), /*share_group=*/9));
  };
  std::shared_ptr<QueuedJob> t1 = grouped(6);
  std::shared_ptr<QueuedJob> t2 = grouped(6);
  std::shared_ptr<QueuedJob> call = Added(queue, NewJob(model_a(), 6));
  // Two groups: 2 motions each, the group's oldest job first.
  TakenBatch batch = queue.TakeBatch(kStart);
  ASSERT_EQ(batch.slices.size(), 2u);
  ExpectSlice(batch.slices[0], *t1, 0, 2);
  ExpectSlice(batch.slices[1], *call, 0, 2);
  batch = queue.TakeBatch(kStart);
  ASSERT_EQ(batch.slices.size(), 2u);
  ExpectSlice(batch.slices[0], *t1, 2, 2);
  ExpectSlice(batch.slices[1], *call, 2, 2);
  // t1 has 2 left: the group's share is filled from t1, then t2.
  batch = queue.TakeBatch(kStart);
  ASSERT_EQ(batch.slices.size(), 2u);
  ExpectSlice(batch.slices[0], *t1, 4, 2);
  ExpectSlice(batch.slices[1], *call, 4, 2);
  // The other call is done: the group alone fills whole batches.
  batch = queue.TakeBatch(kStart);
  ASSERT_EQ(batch.slices.size(), 1u);
  ExpectSlice(batch.slices[0], *t2, 0, 4);
  // Less than a share left in one group: the rest goes to the other.
  std::shared_ptr<QueuedJob> small = Added(queue, NewJob(model_a(), 1));
  batch = queue.TakeBatch(kStart);
  ASSERT_EQ(batch.slices.size(), 2u);
  ExpectSlice(batch.slices[0], *t2, 4, 2);
  ExpectSlice(batch.slices[1], *small, 0, 1);
  EXPECT_FALSE(queue.has_queued_jobs());
}

TEST_F(JobQueueTest, AdmissionLimitIsEnforcedAtAndPastItsEdge) {
  JobQueue queue(Limits());  // at most 10 outstanding motions
  std::shared_ptr<QueuedJob> first = Added(queue, NewJob(model_a(), 8));
  EXPECT_EQ(first->id, 1u);

  std::shared_ptr<QueuedJob> too_many = NewJob(model_a(), 3);
  absl::StatusOr<JobId> refused = queue.Add(too_many);
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_TRUE(absl::StrContains(refused.status().message(), "queue full"))
      << refused.status();
  EXPECT_EQ(too_many->id, 0u);  // nothing kept
  EXPECT_EQ(too_many.use_count(), 1);
  EXPECT_EQ(queue.queued_motions(), 8);
  EXPECT_EQ(queue.outstanding_motions(), 8);

  std::shared_ptr<QueuedJob> fits = Added(queue, NewJob(model_a(), 2));
  EXPECT_EQ(fits->id, 2u);                     // refused jobs take no id
  EXPECT_EQ(queue.outstanding_motions(), 10);  // exactly the limit
  EXPECT_EQ(queue.Add(NewJob(model_a(), 1)).status().code(),
            absl::StatusCode::kResourceExhausted);

  // Dropping frees the space.
  EXPECT_TRUE(queue.Drop(first->id));
  EXPECT_EQ(queue.outstanding_motions(), 2);
  Added(queue, NewJob(model_a(), 8));
  EXPECT_EQ(queue.outstanding_motions(), 10);
}

TEST_F(JobQueueTest, BatchesTakeJobsInArrivalOrder) {
  JobQueue queue(Limits());  // batches of 4
  std::shared_ptr<QueuedJob> a = Added(queue, NewJob(model_a(), 2));
  std::shared_ptr<QueuedJob> b = Added(queue, NewJob(model_a(), 1));
  std::shared_ptr<QueuedJob> c = Added(queue, NewJob(model_a(), 3));
  EXPECT_LT(a->id, b->id);
  EXPECT_LT(b->id, c->id);
  EXPECT_EQ(queue.OldestTakeable(), a.get());

  TakenBatch first = queue.TakeBatch(kStart);
  ASSERT_EQ(first.slices.size(), 3u);
  EXPECT_TRUE(first.expired.empty());
  ExpectSlice(first.slices[0], *a, 0, 2);
  ExpectSlice(first.slices[1], *b, 0, 1);
  ExpectSlice(first.slices[2], *c, 0, 1);  // split: the batch is full
  EXPECT_EQ(queue.queued_motions(), 2);
  EXPECT_EQ(queue.OldestTakeable(), c.get());

  TakenBatch second = queue.TakeBatch(kStart);
  ASSERT_EQ(second.slices.size(), 1u);
  ExpectSlice(second.slices[0], *c, 1, 2);
  EXPECT_EQ(queue.queued_motions(), 0);
  EXPECT_FALSE(queue.has_queued_jobs());
  EXPECT_TRUE(queue.TakeBatch(kStart).slices.empty());
  // Taken is not consumed: every motion still counts against the limit.
  EXPECT_EQ(queue.outstanding_motions(), 6);
}

TEST_F(JobQueueTest, ABatchHoldsOneModelOnly) {
  JobQueue queue(Limits());
  std::shared_ptr<QueuedJob> a1 = Added(queue, NewJob(model_a(), 1));
  std::shared_ptr<QueuedJob> b1 = Added(queue, NewJob(model_b(), 2));
  std::shared_ptr<QueuedJob> a2 = Added(queue, NewJob(model_a(), 2));
  EXPECT_EQ(queue.CountTakeableFor(model_a().get(), 100), 3);
  EXPECT_EQ(queue.CountTakeableFor(model_b().get(), 100), 2);
  EXPECT_EQ(queue.CountTakeableFor(model_a().get(), 1), 1);  // stops early

  // The oldest job's model: a1 and a2, not b1 between them.
  TakenBatch first = queue.TakeBatch(kStart);
  ASSERT_EQ(first.slices.size(), 2u);
  ExpectSlice(first.slices[0], *a1, 0, 1);
  ExpectSlice(first.slices[1], *a2, 0, 2);
  EXPECT_EQ(queue.OldestTakeable(), b1.get());

  TakenBatch second = queue.TakeBatch(kStart);
  ASSERT_EQ(second.slices.size(), 1u);
  ExpectSlice(second.slices[0], *b1, 0, 2);
}

TEST_F(JobQueueTest, FlowControlledJobsAreTakenAWindowAhead) {
  JobQueue queue(Limits());  // window 3, batches of 4
  std::shared_ptr<QueuedJob> slow =
      Added(queue, NewJob(model_a(), 8, kStart, /*flow_controlled=*/true));
  EXPECT_EQ(queue.Takeable(*slow), 3);

  TakenBatch first = queue.TakeBatch(kStart);
  ASSERT_EQ(first.slices.size(), 1u);
  ExpectSlice(first.slices[0], *slow, 0, 3);  // the window, not the batch
  EXPECT_EQ(queue.Takeable(*slow), 0);
  EXPECT_EQ(queue.OldestTakeable(), nullptr);
  EXPECT_TRUE(queue.TakeBatch(kStart).slices.empty());
  EXPECT_EQ(queue.queued_motions(), 5);
  EXPECT_EQ(queue.outstanding_motions(), 8);

  // A later job is taken past the blocked one.
  std::shared_ptr<QueuedJob> other = Added(queue, NewJob(model_a(), 1));
  EXPECT_EQ(queue.OldestTakeable(), other.get());
  TakenBatch past = queue.TakeBatch(kStart);
  ASSERT_EQ(past.slices.size(), 1u);
  ExpectSlice(past.slices[0], *other, 0, 1);

  // Consuming opens the window by as much (and says so once it was shut).
  EXPECT_TRUE(queue.Consume(slow->id, 2, kStart));
  EXPECT_EQ(queue.Takeable(*slow), 2);
  EXPECT_EQ(queue.outstanding_motions(), 7);
  EXPECT_FALSE(queue.Consume(slow->id, 1, kStart));  // it was open
  EXPECT_EQ(queue.Takeable(*slow), 3);
  // No more than was taken is consumed.
  EXPECT_FALSE(queue.Consume(slow->id, 100, kStart));
  EXPECT_EQ(slow->consumed, 3);
  EXPECT_EQ(queue.outstanding_motions(), 6);  // slow's 5 and other's 1
  EXPECT_FALSE(queue.Consume(slow->id, 0, kStart));
  EXPECT_FALSE(queue.Consume(slow->id, -4, kStart));
  EXPECT_EQ(slow->consumed, 3);
}

TEST_F(JobQueueTest, AJobIsForgottenOnceAllItsMotionsAreConsumed) {
  JobQueue queue(Limits());
  std::shared_ptr<QueuedJob> job = Added(queue, NewJob(model_a(), 6));
  queue.TakeBatch(kStart);
  queue.TakeBatch(kStart);
  EXPECT_FALSE(queue.has_queued_jobs());
  EXPECT_EQ(queue.outstanding_motions(), 6);
  EXPECT_FALSE(queue.Consume(job->id, 4, kStart));
  EXPECT_EQ(queue.outstanding_motions(), 2);
  EXPECT_FALSE(queue.Consume(job->id, 2, kStart));
  EXPECT_EQ(queue.outstanding_motions(), 0);
  EXPECT_FALSE(queue.Drop(job->id));  // forgotten
  EXPECT_FALSE(job->cancelled.load());
  EXPECT_FALSE(queue.Consume(job->id, 1, kStart));
  EXPECT_EQ(queue.outstanding_motions(), 0);
}

TEST_F(JobQueueTest, QueuedJobsPastTheirDeadlineAreDropped) {
  JobQueue queue(Limits());
  std::shared_ptr<QueuedJob> soon =
      Added(queue, NewJob(model_a(), 2, kStart, false,
                          /*deadline=*/kStart + absl::Seconds(1)));
  std::shared_ptr<QueuedJob> never = Added(queue, NewJob(model_a(), 1));
  std::shared_ptr<QueuedJob> later =
      Added(queue, NewJob(model_a(), 2, kStart, false,
                          /*deadline=*/kStart + absl::Seconds(2)));

  EXPECT_TRUE(queue.DropExpired(kStart + absl::Milliseconds(999)).empty());
  std::vector<std::shared_ptr<QueuedJob>> expired =
      queue.DropExpired(kStart + absl::Seconds(1));  // at the deadline
  ASSERT_EQ(expired.size(), 1u);
  EXPECT_EQ(expired[0], soon);
  EXPECT_TRUE(soon->cancelled.load());
  EXPECT_FALSE(queue.Drop(soon->id));
  EXPECT_EQ(queue.queued_motions(), 3);
  EXPECT_EQ(queue.outstanding_motions(), 3);

  // TakeBatch drops the expired before it takes.
  TakenBatch batch = queue.TakeBatch(kStart + absl::Seconds(3));
  ASSERT_EQ(batch.expired.size(), 1u);
  EXPECT_EQ(batch.expired[0], later);
  ASSERT_EQ(batch.slices.size(), 1u);
  ExpectSlice(batch.slices[0], *never, 0, 1);
  EXPECT_EQ(queue.queued_motions(), 0);
  EXPECT_EQ(queue.outstanding_motions(), 1);
}

TEST_F(JobQueueTest, AnExpiredJobFreesWhatItWasGeneratedAhead) {
  JobQueue queue(Limits());  // window 3
  std::shared_ptr<QueuedJob> job =
      Added(queue, NewJob(model_a(), 8, kStart, /*flow_controlled=*/true,
                          /*deadline=*/kStart + absl::Seconds(5)));
  queue.TakeBatch(kStart);
  queue.Consume(job->id, 1, kStart);
  EXPECT_EQ(queue.outstanding_motions(), 7);
  ASSERT_EQ(queue.DropExpired(kStart + absl::Seconds(5)).size(), 1u);
  EXPECT_EQ(queue.queued_motions(), 0);
  EXPECT_EQ(queue.outstanding_motions(), 0);
}

TEST_F(JobQueueTest, StalledConsumersAreDroppedAfterTheStallTimeout) {
  JobQueue queue(Limits());  // stall timeout 10 s, window 3
  const absl::Duration stall = Limits().stall_timeout;
  std::shared_ptr<QueuedJob> stuck =
      Added(queue, NewJob(model_a(), 4, kStart, /*flow_controlled=*/true));
  // Nothing waits for a consumer yet: not stalled, however long.
  EXPECT_TRUE(queue.DropStalled(kStart + 100 * stall).empty());

  const absl::Time taken_at = kStart + absl::Seconds(1);
  queue.TakeBatch(taken_at);  // 3 motions wait for the consumer
  // Without flow control, taken motions are consumed by delivery: never
  // stalled.
  std::shared_ptr<QueuedJob> plain = Added(queue, NewJob(model_b(), 1));
  queue.TakeBatch(taken_at);
  // A consumer that keeps consuming is not stalled.
  std::shared_ptr<QueuedJob> reading =
      Added(queue, NewJob(model_a(), 4, kStart, /*flow_controlled=*/true));
  queue.TakeBatch(taken_at);
  queue.Consume(reading->id, 1, taken_at + stall / 2);

  EXPECT_TRUE(
      queue.DropStalled(taken_at + stall - absl::Nanoseconds(1)).empty());
  std::vector<std::shared_ptr<QueuedJob>> stalled =
      queue.DropStalled(taken_at + stall);
  ASSERT_EQ(stalled.size(), 1u);
  EXPECT_EQ(stalled[0], stuck);
  EXPECT_TRUE(stuck->cancelled.load());
  EXPECT_FALSE(queue.Drop(stuck->id));
  EXPECT_EQ(queue.outstanding_motions(), 1 + 3);  // plain's and reading's

  // The consumer that went on reading stalls later, from its last progress.
  stalled = queue.DropStalled(taken_at + stall / 2 + stall);
  ASSERT_EQ(stalled.size(), 1u);
  EXPECT_EQ(stalled[0], reading);
  EXPECT_EQ(queue.outstanding_motions(), 1);
  EXPECT_EQ(queue.queued_motions(), 0);
  EXPECT_FALSE(plain->cancelled.load());
}

TEST_F(JobQueueTest, DroppingAQueuedJobFreesItsShare) {
  JobQueue queue(Limits());
  std::shared_ptr<QueuedJob> job = Added(queue, NewJob(model_a(), 4));
  std::shared_ptr<QueuedJob> other = Added(queue, NewJob(model_a(), 1));
  EXPECT_TRUE(queue.Drop(job->id));
  EXPECT_TRUE(job->cancelled.load());
  EXPECT_EQ(queue.queued_motions(), 1);
  EXPECT_EQ(queue.outstanding_motions(), 1);
  EXPECT_EQ(queue.OldestTakeable(), other.get());
  EXPECT_FALSE(queue.Drop(job->id));  // once
  EXPECT_FALSE(queue.Drop(12345));    // unknown
  EXPECT_EQ(queue.outstanding_motions(), 1);
}

TEST_F(JobQueueTest, DroppingAJobInABatchFreesItsShareAndItsQueuedRest) {
  JobQueue queue(Limits());  // batches of 4
  std::shared_ptr<QueuedJob> job = Added(queue, NewJob(model_a(), 6));
  ASSERT_EQ(queue.TakeBatch(kStart).slices.size(), 1u);  // 4 in a batch
  EXPECT_EQ(queue.queued_motions(), 2);
  EXPECT_EQ(queue.outstanding_motions(), 6);
  EXPECT_TRUE(queue.Drop(job->id));
  EXPECT_TRUE(job->cancelled.load());
  EXPECT_EQ(queue.queued_motions(), 0);
  EXPECT_EQ(queue.outstanding_motions(), 0);
  EXPECT_FALSE(queue.has_queued_jobs());
  EXPECT_TRUE(queue.TakeBatch(kStart).slices.empty());
  // The running batch's delivery is then consumed: ignored.
  EXPECT_FALSE(queue.Consume(job->id, 4, kStart));
  EXPECT_EQ(queue.outstanding_motions(), 0);
}

TEST_F(JobQueueTest, DroppingADeliveredJobFreesWhatWasNotConsumed) {
  JobQueue queue(Limits());  // window 3
  std::shared_ptr<QueuedJob> job =
      Added(queue, NewJob(model_a(), 3, kStart, /*flow_controlled=*/true));
  queue.TakeBatch(kStart);  // all 3 taken: out of the queue
  EXPECT_FALSE(queue.has_queued_jobs());
  queue.Consume(job->id, 1, kStart);
  EXPECT_EQ(queue.queued_motions(), 0);
  EXPECT_EQ(queue.outstanding_motions(), 2);
  EXPECT_TRUE(queue.Drop(job->id));
  EXPECT_EQ(queue.outstanding_motions(), 0);
  EXPECT_FALSE(queue.Drop(job->id));
}

TEST_F(JobQueueTest, DrainingOnStopDropsEveryQueuedJob) {
  JobQueue queue(Limits());  // batches of 4
  std::shared_ptr<QueuedJob> taken = Added(queue, NewJob(model_a(), 2));
  std::shared_ptr<QueuedJob> split = Added(queue, NewJob(model_a(), 3));
  queue.TakeBatch(kStart);  // taken in full, split's first 2
  std::shared_ptr<QueuedJob> queued = Added(queue, NewJob(model_b(), 4));

  std::vector<std::shared_ptr<QueuedJob>> drained = queue.DrainQueued();
  ASSERT_EQ(drained.size(), 2u);
  EXPECT_EQ(drained[0], split);  // oldest first
  EXPECT_EQ(drained[1], queued);
  EXPECT_TRUE(split->cancelled.load());
  EXPECT_TRUE(queued->cancelled.load());
  EXPECT_FALSE(queue.has_queued_jobs());
  EXPECT_EQ(queue.queued_motions(), 0);
  // A job taken in full still waits for its delivery to be consumed.
  EXPECT_FALSE(taken->cancelled.load());
  EXPECT_EQ(queue.outstanding_motions(), 2);
  EXPECT_FALSE(queue.Consume(taken->id, 2, kStart));
  EXPECT_EQ(queue.outstanding_motions(), 0);
  EXPECT_TRUE(queue.DrainQueued().empty());
}

}  // namespace
}  // namespace mugl::server
