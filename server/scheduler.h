// The dynamic batcher: one thread that collects per-motion work from every
// Generate call, forms batches of at most max_batch_size motions of one model
// (each call's pinned model), waits at most max_batch_delay for a batch to
// fill, runs the model on it (Generator::Generate, one MotionSpec per motion
// with the call's seed and the motion's index, so batching never changes a
// motion), and hands each call its motions as soon as their batch is done.
// Large calls are split across batches; calls are served first come, first
// served.
//
// Flow control (jobs with `flow_controlled`): a job's motions are generated
// at most `max_motions_ahead_per_call` ahead of what its sink has consumed
// (Consumed), and a job whose sink consumes nothing for `stall_timeout`
// while motions wait for it is dropped (OnStalled). Every accepted motion
// counts against `max_queued_motions` until it is consumed (or its job is
// cancelled or fails), so the memory held for clients that read slowly or
// not at all is bounded by that limit, whatever the number of calls.
//
// Who may call it: the motion service (Enqueue), the Generate reactors
// (Cancel) and the server (Stop). Thread-safe. MotionSink methods are called
// on the scheduler's delivery thread (so that converting and writing motions
// overlaps the next model call on the batcher thread), never with a
// scheduler lock held, in order; calls for one job never overlap.
#ifndef MUGL_SERVER_SCHEDULER_H_
#define MUGL_SERVER_SCHEDULER_H_

#include <cstdint>
#include <list>
#include <memory>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/container/flat_hash_map.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "motion/motion.h"
#include "server/loaded_model.h"
#include "server/metrics.h"

namespace mugl::server {

struct SchedulerOptions {
  int max_batch_size = 64;  // motions per model call, >= 1
  // >= 0. Zero (the default): a batch fires as soon as the batcher is free
  // and work is queued, so a batch is what queued during the last model
  // call, and nothing waits while the model is idle. See docs/benchmarks.md.
  absl::Duration max_batch_delay = absl::ZeroDuration();
  // Motions accepted and not yet consumed (queued, in a model call, or
  // generated and waiting for the client); >= 1.
  int max_queued_motions = 4096;
  // Flow-controlled jobs (one per Generate call): motions generated ahead of
  // consumption, >= 1.
  int max_motions_ahead_per_call = 128;
  // Flow-controlled jobs: a job with motions waiting for its sink and
  // nothing consumed for this long is dropped (OnStalled); > 0.
  absl::Duration stall_timeout = absl::Seconds(30);
};

// Where a job's motions go.
class MotionSink {
 public:
  virtual ~MotionSink() = default;
  // The job's next motions, consecutive indices in increasing order (those
  // of one batch). The last call carries motion count - 1.
  virtual void OnMotions(std::vector<Motion> motions) = 0;
  // The job ended before all its motions were delivered: the model failed
  // (INTERNAL), its deadline passed while queued (DEADLINE_EXCEEDED) or the
  // scheduler stopped (UNAVAILABLE). Nothing is delivered after it.
  virtual void OnGenerationFailed(const absl::Status& status) = 0;
  // Flow-controlled jobs: the sink consumed nothing for the stall timeout
  // while motions waited for it; the job is forgotten (RESOURCE_EXHAUSTED
  // `status`) and nothing more is delivered. The sink should end its call.
  virtual void OnStalled(const absl::Status& status) {}
};

// Everything that determines a job's motions, and where they go.
struct GenerationJobSpec {
  std::shared_ptr<const LoadedModel> model;  // pinned; not null
  int class_id = 0;
  int viewpoint = 0;
  uint64_t seed = 0;
  OutputOptions options;
  int count = 0;  // motions 0 .. count - 1, count >= 1
  // Work still queued at the deadline is dropped (OnGenerationFailed).
  absl::Time deadline = absl::InfiniteFuture();
  std::shared_ptr<MotionSink> sink;  // not null
  // Generation waits for the sink's Consumed calls (see the file comment);
  // the sink must call Cancel once it is done with the job. Otherwise
  // delivered motions count as consumed, and the scheduler forgets the job
  // after its last delivery.
  bool flow_controlled = false;
};

using JobId = uint64_t;

class BatchScheduler {
 public:
  // Starts the batcher thread. `metrics` may be null; it must outlive this.
  BatchScheduler(const SchedulerOptions& options, ServerMetrics* metrics);
  // Stops (see Stop) and joins the batcher thread.
  ~BatchScheduler();
  BatchScheduler(const BatchScheduler&) = delete;
  BatchScheduler& operator=(const BatchScheduler&) = delete;

  // Queues a job. RESOURCE_EXHAUSTED at once if its motions do not fit under
  // max_queued_motions (counting every accepted motion not yet consumed),
  // UNAVAILABLE after Stop, INVALID_ARGUMENT for a
  // malformed spec: on error nothing is kept and the sink is never called.
  // On success the sink receives every motion, or one OnGenerationFailed,
  // unless the job is cancelled first.
  absl::StatusOr<JobId> Enqueue(GenerationJobSpec spec);

  // Drops the job's queued work, delivers nothing more to its sink (a
  // batch already running finishes, but its motions for the job are
  // discarded; a delivery already under way may still complete, so sinks
  // must ignore what arrives after they cancel) and frees its share of
  // max_queued_motions. No sink method is called for the cancellation
  // itself. Returns false if the job is unknown or already forgotten
  // (finished, failed or cancelled). Never blocks on a model call.
  bool Cancel(JobId id);

  // Flow-controlled jobs: the sink consumed `motions` more of the job's
  // delivered motions (wrote them to the client). Unknown jobs are ignored.
  void Consumed(JobId id, int motions);

  // Refuses new jobs; queued jobs get OnGenerationFailed(UNAVAILABLE); waits
  // for a running batch to finish and every delivery to be made.
  // Idempotent.
  void Stop();

  // Motions queued, not yet taken into a model call.
  int queued_motions() const;
  // Motions accepted and not yet consumed (what max_queued_motions bounds).
  int outstanding_motions() const;
  const SchedulerOptions& options() const { return options_; }

 private:
  struct Job;
  struct Slice;     // motions [first, first + n) of one job in a batch
  struct Delivery;  // one sink call to make on the delivery thread

  void BatcherLoop();
  // How many motions of `model` could be taken now (queued, and within
  // their job's flow-control window), counting up to `limit`.
  int CountTakeableFor(const LoadedModel* model, int limit) const
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  // Motions of `job` that may be taken now.
  int TakeableLocked(const Job& job) const ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  // The oldest queued job with takeable motions, or null.
  const Job* FirstTakeableLocked() const ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  // Flow-controlled jobs with motions waiting and nothing consumed for the
  // stall timeout: forgotten, into `stalled`.
  void SweepStalledLocked(absl::Time now,
                          std::vector<std::shared_ptr<Job>>* stalled)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  // Takes up to max_batch_size motions of the head job's model, dropping
  // jobs whose deadline has passed into `expired`.
  void TakeBatch(absl::Time now, std::vector<Slice>* batch,
                 std::vector<std::shared_ptr<Job>>* expired)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  void RunBatch(std::vector<Slice> batch);
  void Post(std::vector<Delivery> deliveries);
  void DeliveryLoop();
  // Takes the job out of the queue (if queued) and forgets it, freeing its
  // unconsumed motions' share of the limit. Idempotent.
  void ForgetLocked(JobId id) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  // Counts `motions` of a live job as consumed; forgets it when all are.
  void ConsumedLocked(JobId id, int motions) ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  void PublishQueuedLocked() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);

  const SchedulerOptions options_;
  ServerMetrics* const metrics_;

  mutable absl::Mutex mu_;
  absl::CondVar work_available_;
  bool stopping_ ABSL_GUARDED_BY(mu_) = false;
  JobId next_id_ ABSL_GUARDED_BY(mu_) = 1;
  int queued_motions_ ABSL_GUARDED_BY(mu_) = 0;       // not yet taken
  int outstanding_motions_ ABSL_GUARDED_BY(mu_) = 0;  // not yet consumed
  absl::Time last_sweep_ ABSL_GUARDED_BY(mu_);
  // Jobs with queued work, oldest first.
  std::list<std::shared_ptr<Job>> queue_ ABSL_GUARDED_BY(mu_);
  absl::flat_hash_map<JobId, std::list<std::shared_ptr<Job>>::iterator>
      queued_by_id_ ABSL_GUARDED_BY(mu_);
  // Every job not yet forgotten (queued, in a batch, or with motions not
  // yet consumed), so that Cancel and Consumed can find them.
  absl::flat_hash_map<JobId, std::shared_ptr<Job>> live_ ABSL_GUARDED_BY(mu_);

  absl::Mutex delivery_mu_;
  absl::CondVar delivery_ready_;
  std::vector<Delivery> deliveries_ ABSL_GUARDED_BY(delivery_mu_);
  bool delivery_stopping_ ABSL_GUARDED_BY(delivery_mu_) = false;

  absl::Mutex stop_mu_;  // serialises Stop
  std::thread batcher_;
  std::thread deliverer_;
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_SCHEDULER_H_
