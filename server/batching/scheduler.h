// The dynamic batcher: one thread that collects per-motion work from every
// Generate call, forms batches of at most max_batch_size motions of one model
// (each call's pinned model), waits at most max_batch_delay for a batch to
// fill, runs the model on it (Generator::Generate, or the options' model
// call, one MotionSpec per motion with the call's seed and the motion's
// index, so batching never changes a motion), and hands each call its
// motions as soon as their batch is done. Large calls are split across
// batches; each batch first gives every call with work an equal share of it
// (a timeline's candidate jobs count as one call: share_group), then fills
// up first come, first served (JobQueue::TakeBatch). The jobs and their
// accounting are kept by a JobQueue (job_queue.h) under the scheduler's
// mutex.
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
#ifndef MUGL_SERVER_BATCHING_SCHEDULER_H_
#define MUGL_SERVER_BATCHING_SCHEDULER_H_

#include <functional>
#include <memory>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "absl/types/span.h"
#include "motion/motion.h"
#include "server/batching/generation_job.h"
#include "server/batching/job_queue.h"
#include "server/models/loaded_model.h"
#include "server/ops/metrics.h"

namespace mugl::server {

// Runs `model` on one batch: one motion per spec, in order, or an error.
// Called on the batcher thread only, one batch at a time.
using ModelCall = std::function<absl::StatusOr<std::vector<Motion>>(
    const LoadedModel& model, absl::Span<const MotionSpec> specs)>;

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
  int max_motions_ahead_per_call = 32;
  // Flow-controlled jobs: a job with motions waiting for its sink and
  // nothing consumed for this long is dropped (OnStalled); > 0.
  absl::Duration stall_timeout = absl::Seconds(30);
  // How a batch is run. Empty (the default and what the server uses):
  // `model.generator->Generate(specs)`. Tests put a fake here.
  ModelCall model_call;
};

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
  struct Delivery;     // one sink call to make on the delivery thread
  struct BatcherWork;  // what the batcher found to do

  void BatcherLoop();
  // Waits for a batch to fire, a sweep to drop jobs, or Stop; takes what
  // there is to do.
  BatcherWork AwaitWork() ABSL_LOCKS_EXCLUDED(mu_);
  // The sink calls for the jobs `work` dropped (expired, stalled, refused).
  std::vector<Delivery> FailuresOf(BatcherWork& work) const;
  void RunBatch(std::vector<BatchSlice> batch) ABSL_LOCKS_EXCLUDED(mu_);
  void Post(std::vector<Delivery> deliveries) ABSL_LOCKS_EXCLUDED(delivery_mu_);
  void DeliveryLoop();
  void PublishQueuedLocked() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);

  const SchedulerOptions options_;
  const ModelCall model_call_;  // never empty
  ServerMetrics* const metrics_;

  mutable absl::Mutex mu_;
  absl::CondVar work_available_;
  bool stopping_ ABSL_GUARDED_BY(mu_) = false;
  absl::Time last_sweep_ ABSL_GUARDED_BY(mu_);
  JobQueue jobs_ ABSL_GUARDED_BY(mu_);

  absl::Mutex delivery_mu_;
  absl::CondVar delivery_ready_;
  std::vector<Delivery> deliveries_ ABSL_GUARDED_BY(delivery_mu_);
  bool delivery_stopping_ ABSL_GUARDED_BY(delivery_mu_) = false;

  absl::Mutex stop_mu_;  // serialises Stop
  std::thread batcher_;
  std::thread deliverer_;
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_BATCHING_SCHEDULER_H_
