#include "server/batching/scheduler.h"

#include <algorithm>
#include <atomic>
#include <iterator>
#include <utility>
#include <variant>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "server/ops/log.h"

namespace mugl::server {

struct BatchScheduler::Delivery {
  struct Motions {  // OnMotions, unless the job was cancelled meanwhile
    std::vector<Motion> motions;
  };
  struct Failed {  // OnGenerationFailed
    absl::Status status;
  };
  struct Stalled {  // OnStalled
    absl::Status status;
  };

  std::shared_ptr<QueuedJob> job;
  std::variant<Motions, Failed, Stalled> what;
};

struct BatchScheduler::BatcherWork {
  std::vector<BatchSlice> batch;  // of one model; may be empty
  // Jobs dropped under the lock, to be told outside it.
  std::vector<std::shared_ptr<QueuedJob>> expired;  // deadline passed
  std::vector<std::shared_ptr<QueuedJob>> stalled;  // consumer stalled
  std::vector<std::shared_ptr<QueuedJob>> refused;  // queued at Stop
  bool stop = false;
};

namespace {

ModelCall ModelCallOrGenerator(ModelCall model_call) {
  if (model_call) return model_call;
  return [](const LoadedModel& model, absl::Span<const MotionSpec> specs) {
    return model.generator->Generate(specs);
  };
}

JobQueue::Limits JobQueueLimits(const SchedulerOptions& options) {
  JobQueue::Limits limits;
  limits.max_batch_size = options.max_batch_size;
  limits.max_queued_motions = options.max_queued_motions;
  limits.max_motions_ahead_per_call = options.max_motions_ahead_per_call;
  limits.stall_timeout = options.stall_timeout;
  return limits;
}

}  // namespace

BatchScheduler::BatchScheduler(const SchedulerOptions& options,
                               ServerMetrics* metrics)
    : options_(options),
      model_call_(ModelCallOrGenerator(options.model_call)),
      metrics_(metrics),
      jobs_(JobQueueLimits(options)) {
  deliverer_ = std::thread([this] { DeliveryLoop(); });
  batcher_ = std::thread([this] { BatcherLoop(); });
}

BatchScheduler::~BatchScheduler() { Stop(); }

absl::StatusOr<JobId> BatchScheduler::Enqueue(GenerationJobSpec spec) {
  if (spec.model == nullptr || spec.sink == nullptr || spec.request.count < 1) {
    return absl::InvalidArgumentError(
        "scheduler: a job needs a model, a sink and count >= 1");
  }
  // Made before the lock, and (if refused) freed after it.
  auto job = std::make_shared<QueuedJob>(std::move(spec), absl::Now());
  absl::MutexLock lock(&mu_);
  if (stopping_) {
    return absl::UnavailableError("the server is shutting down");
  }
  const bool was_empty = !jobs_.has_queued_jobs();
  absl::StatusOr<JobId> id = jobs_.Add(job);
  if (!id.ok()) return id.status();
  PublishQueuedLocked();
  // The batcher waits for a full batch or the delay of the oldest job it
  // can take from; it only needs waking when either may have changed.
  if (was_empty || jobs_.queued_motions() >= options_.max_batch_size ||
      jobs_.OldestTakeable() == job.get()) {
    work_available_.Signal();
  }
  return id;
}

bool BatchScheduler::Cancel(JobId id) {
  absl::MutexLock lock(&mu_);
  if (!jobs_.Drop(id)) return false;
  PublishQueuedLocked();
  return true;
}

void BatchScheduler::Consumed(JobId id, int motions) {
  const absl::Time now = absl::Now();
  absl::MutexLock lock(&mu_);
  if (jobs_.Consume(id, motions, now)) work_available_.Signal();
  PublishQueuedLocked();
}

void BatchScheduler::Stop() {
  absl::MutexLock stop_lock(&stop_mu_);
  {
    absl::MutexLock lock(&mu_);
    stopping_ = true;
    work_available_.Signal();
  }
  if (batcher_.joinable()) batcher_.join();
  {
    absl::MutexLock lock(&delivery_mu_);
    delivery_stopping_ = true;
    delivery_ready_.Signal();
  }
  if (deliverer_.joinable()) deliverer_.join();
}

void BatchScheduler::Post(std::vector<Delivery> deliveries) {
  if (deliveries.empty()) return;
  absl::MutexLock lock(&delivery_mu_);
  for (Delivery& delivery : deliveries) {
    deliveries_.push_back(std::move(delivery));
  }
  delivery_ready_.Signal();
}

void BatchScheduler::DeliveryLoop() {
  while (true) {
    std::vector<Delivery> work;
    {
      absl::MutexLock lock(&delivery_mu_);
      while (deliveries_.empty() && !delivery_stopping_) {
        delivery_ready_.Wait(&delivery_mu_);
      }
      if (deliveries_.empty()) return;  // stopping, and all delivered
      work.swap(deliveries_);
    }
    // Jobs without flow control consume their motions as they are
    // delivered.
    std::vector<std::pair<JobId, int>> delivered;
    for (Delivery& delivery : work) {
      QueuedJob& job = *delivery.job;
      MotionSink& sink = *job.spec.sink;
      if (auto* motions = std::get_if<Delivery::Motions>(&delivery.what)) {
        const int n = static_cast<int>(motions->motions.size());
        if (!job.cancelled.load(std::memory_order_acquire)) {
          sink.OnMotions(std::move(motions->motions));
        }
        if (!job.spec.flow_controlled) delivered.emplace_back(job.id, n);
      } else if (auto* failed = std::get_if<Delivery::Failed>(&delivery.what)) {
        sink.OnGenerationFailed(failed->status);
      } else {
        sink.OnStalled(std::get<Delivery::Stalled>(delivery.what).status);
      }
    }
    if (!delivered.empty()) {
      const absl::Time now = absl::Now();
      absl::MutexLock lock(&mu_);
      for (const auto& [id, n] : delivered) jobs_.Consume(id, n, now);
      PublishQueuedLocked();
    }
  }
}

int BatchScheduler::queued_motions() const {
  absl::MutexLock lock(&mu_);
  return jobs_.queued_motions();
}

int BatchScheduler::outstanding_motions() const {
  absl::MutexLock lock(&mu_);
  return jobs_.outstanding_motions();
}

void BatchScheduler::PublishQueuedLocked() {
  if (metrics_ != nullptr) {
    metrics_->SetQueuedMotions(jobs_.queued_motions());
    metrics_->SetOutstandingMotions(jobs_.outstanding_motions());
  }
}

void BatchScheduler::BatcherLoop() {
  while (true) {
    BatcherWork work = AwaitWork();
    Post(FailuresOf(work));
    if (work.stop) return;
    if (!work.batch.empty()) RunBatch(std::move(work.batch));
  }
}

BatchScheduler::BatcherWork BatchScheduler::AwaitWork() {
  BatcherWork work;
  absl::MutexLock lock(&mu_);
  // A batch fires when the oldest takeable job's delay or deadline passed,
  // or a full batch of its model is takeable. Wakes at least every sweep
  // interval, to drop stalled jobs and jobs whose deadline passed while
  // they waited for their client.
  const absl::Duration sweep_every =
      std::min(absl::Seconds(1), options_.stall_timeout / 4);
  while (!stopping_) {
    const absl::Time now = absl::Now();
    if (now - last_sweep_ >= sweep_every) {
      last_sweep_ = now;
      work.stalled = jobs_.DropStalled(now);
      work.expired = jobs_.DropExpired(now);
      if (!work.stalled.empty() || !work.expired.empty()) {
        PublishQueuedLocked();
        return work;
      }
    }
    const QueuedJob* head = jobs_.OldestTakeable();
    if (head == nullptr) {
      work_available_.WaitWithTimeout(&mu_, sweep_every);
      continue;
    }
    const absl::Time fire = head->enqueued_at + options_.max_batch_delay;
    if (now >= fire || now >= head->spec.deadline ||
        jobs_.CountTakeableFor(head->spec.model.get(),
                               options_.max_batch_size) >=
            options_.max_batch_size) {
      TakenBatch taken = jobs_.TakeBatch(now);
      PublishQueuedLocked();
      work.batch = std::move(taken.slices);
      work.expired = std::move(taken.expired);
      return work;
    }
    work_available_.WaitWithDeadline(
        &mu_, std::min({fire, head->spec.deadline, now + sweep_every}));
  }
  work.stop = true;
  work.refused = jobs_.DrainQueued();
  PublishQueuedLocked();
  return work;
}

std::vector<BatchScheduler::Delivery> BatchScheduler::FailuresOf(
    BatcherWork& work) const {
  std::vector<Delivery> failures;
  for (std::shared_ptr<QueuedJob>& job : work.expired) {
    failures.push_back(
        Delivery{std::move(job),
                 Delivery::Failed{absl::DeadlineExceededError(
                     "the deadline passed while the request was queued")}});
  }
  for (std::shared_ptr<QueuedJob>& job : work.refused) {
    failures.push_back(
        Delivery{std::move(job), Delivery::Failed{absl::UnavailableError(
                                     "the server is shutting down")}});
  }
  for (std::shared_ptr<QueuedJob>& job : work.stalled) {
    LogEvent(
        LogLevel::kWarning, "slow_client_dropped",
        {{"job", job->id},
         {"motions_waiting", job->next_index - job->consumed},
         {"stall_timeout_s", absl::ToDoubleSeconds(options_.stall_timeout)}});
    failures.push_back(
        Delivery{std::move(job),
                 Delivery::Stalled{absl::ResourceExhaustedError(absl::StrCat(
                     "the client read no motion for ",
                     absl::FormatDuration(options_.stall_timeout),
                     " while motions waited for it; the call is dropped"))}});
  }
  return failures;
}

void BatchScheduler::RunBatch(std::vector<BatchSlice> batch) {
  const absl::Time start = absl::Now();
  std::vector<MotionSpec> specs;
  for (const BatchSlice& slice : batch) {
    if (metrics_ != nullptr) {
      metrics_->RecordQueueWait(start - slice.job->enqueued_at, slice.count);
    }
    const GenerationRequest& job = slice.job->spec.request;
    for (int i = 0; i < slice.count; ++i) {
      specs.push_back(MotionSpec{job.class_id, job.viewpoint, job.seed,
                                 static_cast<int64_t>(slice.first + i),
                                 job.options});
    }
  }
  // Every slice is of the same model (JobQueue::TakeBatch).
  const LoadedModel& model = *batch.front().job->spec.model;
  absl::StatusOr<std::vector<Motion>> motions = model_call_(model, specs);
  if (metrics_ != nullptr) {
    metrics_->RecordModelCall(absl::Now() - start,
                              static_cast<int>(specs.size()));
  }

  if (!motions.ok()) {
    LogEvent(LogLevel::kError, "model_call_failed",
             {{"model_version", model.checkpoint_id()},
              {"batch_size", specs.size()},
              {"error", motions.status().ToString()}});
    const absl::Status failure = absl::InternalError(
        absl::StrCat("the model failed: ", motions.status().message()));
    std::vector<Delivery> failed;
    {
      absl::MutexLock lock(&mu_);
      for (const BatchSlice& slice : batch) {
        // Jobs already dropped (cancelled, stalled) are not told again.
        if (!jobs_.Drop(slice.job->id)) continue;
        failed.push_back(Delivery{slice.job, Delivery::Failed{failure}});
      }
      PublishQueuedLocked();
    }
    Post(std::move(failed));
    return;
  }
  if (metrics_ != nullptr) {
    metrics_->AddMotionsGenerated(static_cast<int>(motions->size()));
  }

  std::vector<Delivery> deliveries;
  deliveries.reserve(batch.size());
  size_t offset = 0;
  for (BatchSlice& slice : batch) {
    const size_t begin = offset;
    offset += slice.count;
    deliveries.push_back(
        Delivery{std::move(slice.job),
                 Delivery::Motions{std::vector<Motion>(
                     std::make_move_iterator(motions->begin() + begin),
                     std::make_move_iterator(motions->begin() + offset))}});
  }
  Post(std::move(deliveries));
}

}  // namespace mugl::server
