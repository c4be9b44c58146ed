#include "server/scheduler.h"

#include <algorithm>
#include <atomic>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "server/log.h"

namespace mugl::server {

struct BatchScheduler::Job {
  JobId id = 0;
  GenerationJobSpec spec;
  absl::Time enqueued_at;
  // Guarded by the scheduler's mu_: the first motion not yet taken into a
  // batch; motions consumed (delivered, or for flow-controlled jobs
  // acknowledged by the sink); when the job last made progress (enqueued,
  // taken into a batch, or consumed).
  int next_index = 0;
  int consumed = 0;
  absl::Time last_progress;
  // Set by Cancel or a failure; read by the delivery thread before it
  // delivers motions.
  std::atomic<bool> cancelled{false};
};

struct BatchScheduler::Delivery {
  std::shared_ptr<Job> job;
  std::vector<Motion> motions;  // delivered if `failure` is OK
  absl::Status failure;
  bool stalled = false;  // OnStalled(failure) instead of OnGenerationFailed
};

struct BatchScheduler::Slice {
  std::shared_ptr<Job> job;
  int first = 0;
  int count = 0;
  bool last = false;  // the job has no motions after these
};

BatchScheduler::BatchScheduler(const SchedulerOptions& options,
                               ServerMetrics* metrics)
    : options_(options), metrics_(metrics) {
  deliverer_ = std::thread([this] { DeliveryLoop(); });
  batcher_ = std::thread([this] { BatcherLoop(); });
}

BatchScheduler::~BatchScheduler() { Stop(); }

absl::StatusOr<JobId> BatchScheduler::Enqueue(GenerationJobSpec spec) {
  if (spec.model == nullptr || spec.sink == nullptr || spec.count < 1) {
    return absl::InvalidArgumentError(
        "scheduler: a job needs a model, a sink and count >= 1");
  }
  auto job = std::make_shared<Job>();
  job->spec = std::move(spec);
  job->enqueued_at = absl::Now();
  job->last_progress = job->enqueued_at;
  const int count = job->spec.count;
  absl::MutexLock lock(&mu_);
  if (stopping_) {
    return absl::UnavailableError("the server is shutting down");
  }
  if (count > options_.max_queued_motions - outstanding_motions_) {
    return absl::ResourceExhaustedError(absl::StrCat(
        "queue full: ", outstanding_motions_,
        " motions queued or not yet sent, ", count,
        " more would pass the limit of ", options_.max_queued_motions,
        "; retry later"));
  }
  job->id = next_id_++;
  const bool was_empty = queue_.empty();
  queue_.push_back(job);
  queued_by_id_[job->id] = std::prev(queue_.end());
  live_[job->id] = job;
  queued_motions_ += count;
  outstanding_motions_ += count;
  PublishQueuedLocked();
  // The batcher waits for a full batch or the delay of the oldest job it
  // can take from; it only needs waking when either may have changed.
  if (was_empty || queued_motions_ >= options_.max_batch_size ||
      FirstTakeableLocked() == job.get()) {
    work_available_.Signal();
  }
  return job->id;
}

bool BatchScheduler::Cancel(JobId id) {
  absl::MutexLock lock(&mu_);
  auto live = live_.find(id);
  if (live == live_.end()) return false;
  live->second->cancelled.store(true, std::memory_order_release);
  ForgetLocked(id);
  return true;
}

void BatchScheduler::Consumed(JobId id, int motions) {
  absl::MutexLock lock(&mu_);
  ConsumedLocked(id, motions);
}

void BatchScheduler::ConsumedLocked(JobId id, int motions) {
  auto live = live_.find(id);
  if (live == live_.end() || motions <= 0) return;
  Job& job = *live->second;
  const bool was_blocked = TakeableLocked(job) == 0;
  motions = std::min(motions, job.next_index - job.consumed);
  job.consumed += motions;
  job.last_progress = absl::Now();
  outstanding_motions_ -= motions;
  if (job.consumed == job.spec.count) {
    live_.erase(live);
  } else if (was_blocked && job.next_index < job.spec.count) {
    work_available_.Signal();  // its window opened
  }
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
      Job& job = *delivery.job;
      if (delivery.stalled) {
        job.spec.sink->OnStalled(delivery.failure);
      } else if (!delivery.failure.ok()) {
        job.spec.sink->OnGenerationFailed(delivery.failure);
      } else {
        const int n = static_cast<int>(delivery.motions.size());
        if (!job.cancelled.load(std::memory_order_acquire)) {
          job.spec.sink->OnMotions(std::move(delivery.motions));
        }
        if (!job.spec.flow_controlled) delivered.emplace_back(job.id, n);
      }
    }
    if (!delivered.empty()) {
      absl::MutexLock lock(&mu_);
      for (const auto& [id, n] : delivered) ConsumedLocked(id, n);
    }
  }
}

int BatchScheduler::queued_motions() const {
  absl::MutexLock lock(&mu_);
  return queued_motions_;
}

int BatchScheduler::outstanding_motions() const {
  absl::MutexLock lock(&mu_);
  return outstanding_motions_;
}

void BatchScheduler::ForgetLocked(JobId id) {
  auto queued = queued_by_id_.find(id);
  if (queued != queued_by_id_.end()) {
    const Job& job = **queued->second;
    queued_motions_ -= job.spec.count - job.next_index;
    queue_.erase(queued->second);
    queued_by_id_.erase(queued);
  }
  auto live = live_.find(id);
  if (live != live_.end()) {
    const Job& job = *live->second;
    outstanding_motions_ -= job.spec.count - job.consumed;
    live_.erase(live);
  }
  PublishQueuedLocked();
}

void BatchScheduler::PublishQueuedLocked() {
  if (metrics_ != nullptr) {
    metrics_->SetQueuedMotions(queued_motions_);
    metrics_->SetOutstandingMotions(outstanding_motions_);
  }
}

int BatchScheduler::TakeableLocked(const Job& job) const {
  const int remaining = job.spec.count - job.next_index;
  if (!job.spec.flow_controlled) return remaining;
  const int ahead = job.next_index - job.consumed;
  return std::max(
      0, std::min(remaining, options_.max_motions_ahead_per_call - ahead));
}

const BatchScheduler::Job* BatchScheduler::FirstTakeableLocked() const {
  for (const std::shared_ptr<Job>& job : queue_) {
    if (TakeableLocked(*job) > 0) return job.get();
  }
  return nullptr;
}

int BatchScheduler::CountTakeableFor(const LoadedModel* model,
                                     int limit) const {
  int count = 0;
  for (const std::shared_ptr<Job>& job : queue_) {
    if (job->spec.model.get() != model) continue;
    count += TakeableLocked(*job);
    if (count >= limit) break;
  }
  return count;
}

void BatchScheduler::SweepStalledLocked(
    absl::Time now, std::vector<std::shared_ptr<Job>>* stalled) {
  std::vector<JobId> ids;
  for (const auto& [id, job] : live_) {
    if (job->spec.flow_controlled && job->next_index > job->consumed &&
        now - job->last_progress >= options_.stall_timeout) {
      ids.push_back(id);
      stalled->push_back(job);
    }
  }
  for (JobId id : ids) {
    live_[id]->cancelled.store(true, std::memory_order_release);
    ForgetLocked(id);
  }
}

void BatchScheduler::TakeBatch(absl::Time now, std::vector<Slice>* batch,
                               std::vector<std::shared_ptr<Job>>* expired) {
  const LoadedModel* model = nullptr;
  int space = options_.max_batch_size;
  for (auto it = queue_.begin(); it != queue_.end() && space > 0;) {
    std::shared_ptr<Job> job = *it;
    ++it;  // `job` may be removed below
    if (job->spec.deadline <= now) {
      job->cancelled.store(true, std::memory_order_release);
      ForgetLocked(job->id);
      expired->push_back(std::move(job));
      continue;
    }
    const int takeable = TakeableLocked(*job);
    if (takeable == 0) continue;  // waiting for its client
    if (model == nullptr) model = job->spec.model.get();
    if (job->spec.model.get() != model) continue;
    const int take = std::min(space, takeable);
    Slice slice{job, job->next_index, take, false};
    space -= take;
    job->next_index += take;
    job->last_progress = now;
    queued_motions_ -= take;
    if (job->next_index == job->spec.count) {
      slice.last = true;
      queue_.erase(queued_by_id_[job->id]);
      queued_by_id_.erase(job->id);
    }
    batch->push_back(std::move(slice));
  }
  PublishQueuedLocked();
}

void BatchScheduler::BatcherLoop() {
  while (true) {
    std::vector<Slice> batch;
    std::vector<std::shared_ptr<Job>> expired;
    std::vector<std::shared_ptr<Job>> refused;
    std::vector<std::shared_ptr<Job>> stalled;
    bool stop = false;
    {
      absl::MutexLock lock(&mu_);
      // Waits for a batch to fire: the oldest takeable job's delay passed
      // or a full batch of its model is takeable. Wakes at least every
      // sweep interval, to drop stalled jobs and jobs whose deadline passed
      // while they waited for their client.
      const absl::Duration sweep_every =
          std::min(absl::Seconds(1), options_.stall_timeout / 4);
      while (true) {
        if (stopping_) break;
        const absl::Time now = absl::Now();
        if (now - last_sweep_ >= sweep_every) {
          last_sweep_ = now;
          SweepStalledLocked(now, &stalled);
          for (auto it = queue_.begin(); it != queue_.end();) {
            std::shared_ptr<Job> job = *it++;
            if (job->spec.deadline <= now) {
              job->cancelled.store(true, std::memory_order_release);
              ForgetLocked(job->id);
              expired.push_back(std::move(job));
            }
          }
          if (!stalled.empty() || !expired.empty()) break;
        }
        const Job* head = FirstTakeableLocked();
        if (head == nullptr) {
          work_available_.WaitWithTimeout(&mu_, sweep_every);
          continue;
        }
        const absl::Time fire = head->enqueued_at + options_.max_batch_delay;
        if (now >= fire || now >= head->spec.deadline ||
            CountTakeableFor(head->spec.model.get(), options_.max_batch_size) >=
                options_.max_batch_size) {
          TakeBatch(now, &batch, &expired);
          break;
        }
        work_available_.WaitWithDeadline(
            &mu_, std::min({fire, head->spec.deadline, now + sweep_every}));
      }
      if (stopping_) {
        stop = true;
        for (std::shared_ptr<Job>& job : queue_) {
          job->cancelled.store(true, std::memory_order_release);
          refused.push_back(job);
        }
        for (const std::shared_ptr<Job>& job : refused) ForgetLocked(job->id);
        PublishQueuedLocked();
      }
    }
    std::vector<Delivery> failures;
    for (std::shared_ptr<Job>& job : expired) {
      failures.push_back(
          Delivery{std::move(job),
                   {},
                   absl::DeadlineExceededError(
                       "the deadline passed while the request was queued"),
                   false});
    }
    for (std::shared_ptr<Job>& job : refused) {
      failures.push_back(
          Delivery{std::move(job),
                   {},
                   absl::UnavailableError("the server is shutting down"),
                   false});
    }
    for (std::shared_ptr<Job>& job : stalled) {
      LogEvent(LogLevel::kWarning, "slow_client_dropped",
               {{"job", job->id},
                {"motions_waiting", job->next_index - job->consumed},
                {"stall_timeout_s",
                 absl::ToDoubleSeconds(options_.stall_timeout)}});
      failures.push_back(Delivery{
          std::move(job),
          {},
          absl::ResourceExhaustedError(absl::StrCat(
              "the client read no motion for ",
              absl::FormatDuration(options_.stall_timeout),
              " while motions waited for it; the call is dropped")),
          true});
    }
    Post(std::move(failures));
    if (stop) return;
    if (!batch.empty()) RunBatch(std::move(batch));
  }
}

void BatchScheduler::RunBatch(std::vector<Slice> batch) {
  const absl::Time start = absl::Now();
  std::vector<MotionSpec> specs;
  for (const Slice& slice : batch) {
    if (metrics_ != nullptr) {
      metrics_->RecordQueueWait(start - slice.job->enqueued_at, slice.count);
    }
    const GenerationJobSpec& job = slice.job->spec;
    for (int i = 0; i < slice.count; ++i) {
      specs.push_back(MotionSpec{job.class_id, job.viewpoint, job.seed,
                                 static_cast<int64_t>(slice.first + i),
                                 job.options});
    }
  }
  // Every slice is of the same model (TakeBatch).
  const Generator& generator = *batch.front().job->spec.model->generator;
  absl::StatusOr<std::vector<Motion>> motions = generator.Generate(specs);
  if (metrics_ != nullptr) {
    metrics_->RecordModelCall(absl::Now() - start,
                              static_cast<int>(specs.size()));
  }

  if (!motions.ok()) {
    LogEvent(LogLevel::kError, "model_call_failed",
             {{"model_version", generator.model_version()},
              {"batch_size", specs.size()},
              {"error", motions.status().ToString()}});
    std::vector<Delivery> failed;
    {
      absl::MutexLock lock(&mu_);
      for (const Slice& slice : batch) {
        Job& job = *slice.job;
        if (job.cancelled.exchange(true)) continue;  // already told or gone
        ForgetLocked(job.id);
        failed.push_back(
            Delivery{slice.job,
                     {},
                     absl::InternalError(absl::StrCat(
                         "the model failed: ", motions.status().message())),
                     false});
      }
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
  for (Slice& slice : batch) {
    const size_t begin = offset;
    offset += slice.count;
    deliveries.push_back(Delivery{
        std::move(slice.job),
        std::vector<Motion>(std::make_move_iterator(motions->begin() + begin),
                            std::make_move_iterator(motions->begin() + offset)),
        absl::OkStatus(), false});
  }
  Post(std::move(deliveries));
}

}  // namespace mugl::server
