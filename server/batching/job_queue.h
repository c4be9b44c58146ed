// The batch scheduler's jobs and their accounting: the jobs with queued work
// (oldest first), every job not yet forgotten, how many motions are queued
// (not yet taken into a model call) and outstanding (accepted and not yet
// consumed, what max_queued_motions bounds), each flow-controlled job's
// window, and the ways a job leaves: consumed, dropped (cancelled, failed),
// expired, stalled, or drained when the scheduler stops. It decides nothing
// about time by itself: every call that needs the time is given `now`.
//
// Who may call it: BatchScheduler (scheduler.h), and its unit tests.
// Not thread-safe: the scheduler guards it, and the progress fields of its
// QueuedJobs, with its mutex. Only QueuedJob::cancelled may be read without
// that mutex (by the scheduler's delivery thread).
#ifndef MUGL_SERVER_BATCHING_JOB_QUEUE_H_
#define MUGL_SERVER_BATCHING_JOB_QUEUE_H_

#include <atomic>
#include <list>
#include <memory>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "server/batching/generation_job.h"
#include "server/models/loaded_model.h"

namespace mugl::server {

// One accepted job and its progress.
struct QueuedJob {
  QueuedJob(GenerationJobSpec spec_in, absl::Time enqueued_at_in)
      : spec(std::move(spec_in)),
        enqueued_at(enqueued_at_in),
        last_progress(enqueued_at_in) {}

  JobId id = 0;  // set by JobQueue::Add
  const GenerationJobSpec spec;
  const absl::Time enqueued_at;
  // Guarded by the owner's mutex: the first motion not yet taken into a
  // batch; motions consumed (delivered, or for flow-controlled jobs
  // acknowledged by the sink); when the job last made progress (enqueued,
  // taken into a batch, or consumed).
  int next_index = 0;
  int consumed = 0;
  absl::Time last_progress;
  // Set when the job is dropped (cancelled, failed, expired, stalled,
  // drained); read by the delivery thread before it delivers motions.
  std::atomic<bool> cancelled{false};
};

// Motions [first, first + count) of one job, taken into a batch.
struct BatchSlice {
  std::shared_ptr<QueuedJob> job;
  int first = 0;
  int count = 0;
};

// What TakeBatch took, and the jobs it found past their deadline (dropped).
struct TakenBatch {
  std::vector<BatchSlice> slices;  // of one model; may be empty
  std::vector<std::shared_ptr<QueuedJob>> expired;
};

class JobQueue {
 public:
  struct Limits {
    int max_batch_size = 64;              // motions per batch, >= 1
    int max_queued_motions = 4096;        // outstanding motions, >= 1
    int max_motions_ahead_per_call = 32;  // flow-control window, >= 1
    absl::Duration stall_timeout = absl::Seconds(30);  // > 0
  };

  explicit JobQueue(const Limits& limits) : limits_(limits) {}
  JobQueue(const JobQueue&) = delete;
  JobQueue& operator=(const JobQueue&) = delete;

  // Accepts `job` (fresh from its constructor), queued last, and gives it
  // its id. RESOURCE_EXHAUSTED if its motions do not fit under
  // max_queued_motions with every outstanding one; then nothing is kept.
  absl::StatusOr<JobId> Add(const std::shared_ptr<QueuedJob>& job);

  // Drops a job that is not yet forgotten: marks it cancelled, takes it out
  // of the queue and forgets it, freeing its unconsumed motions' share of
  // max_queued_motions. False if the job is unknown or already forgotten.
  bool Drop(JobId id);

  // Counts `motions` more of the job's taken motions as consumed (at most
  // those taken and not yet consumed); forgets the job when all are. True
  // if this opened the window of a job that was waiting for its consumer
  // (work became takeable). Unknown jobs and motions <= 0 are ignored.
  bool Consume(JobId id, int motions, absl::Time now);

  // Motions of `job` that may be taken now: those still queued, for
  // flow-controlled jobs within max_motions_ahead_per_call of consumption.
  int Takeable(const QueuedJob& job) const;
  // Takeable motions of `model`'s queued jobs, counted up to `limit`.
  int CountTakeableFor(const LoadedModel* model, int limit) const;
  // The oldest queued job with takeable motions, or null.
  const QueuedJob* OldestTakeable() const;

  // Drops the queued jobs whose deadline is at or before `now` (see Drop),
  // then takes up to max_batch_size takeable motions of the oldest takeable
  // job's model only: first up to an equal share of the batch for each share
  // group with takeable work (GenerationJobSpec::share_group; a job is its
  // own group unless it names one), oldest job first, then what is left of
  // the batch, oldest job first. So a call of many jobs (a timeline) gets
  // one call's share while others wait, and the batch is as full as before. A
  // job whose last motion is taken leaves the queue but stays known until
  // consumed or dropped.
  TakenBatch TakeBatch(absl::Time now);

  // Drops the queued jobs whose deadline is at or before `now`; returns
  // them, oldest first.
  std::vector<std::shared_ptr<QueuedJob>> DropExpired(absl::Time now);
  // Drops the flow-controlled jobs with motions waiting for their consumer
  // and no progress for stall_timeout; returns them.
  std::vector<std::shared_ptr<QueuedJob>> DropStalled(absl::Time now);
  // Drops every queued job (the scheduler stops); returns them, oldest
  // first. Jobs taken in full and not yet consumed stay known.
  std::vector<std::shared_ptr<QueuedJob>> DrainQueued();

  bool has_queued_jobs() const { return !queue_.empty(); }
  int queued_motions() const { return queued_motions_; }
  int outstanding_motions() const { return outstanding_motions_; }

 private:
  using Queue = std::list<std::shared_ptr<QueuedJob>>;
  using LiveJobs = absl::flat_hash_map<JobId, std::shared_ptr<QueuedJob>>;

  // Drop, given where the job is in live_.
  void Forget(LiveJobs::iterator live);

  const Limits limits_;
  JobId next_id_ = 1;
  int queued_motions_ = 0;       // not yet taken
  int outstanding_motions_ = 0;  // not yet consumed
  // Jobs with queued work, oldest first, and where each is in it.
  Queue queue_;
  absl::flat_hash_map<JobId, Queue::iterator> queued_by_id_;
  // Every job not yet forgotten (queued, in a batch, or with motions not
  // yet consumed).
  LiveJobs live_;
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_BATCHING_JOB_QUEUE_H_
