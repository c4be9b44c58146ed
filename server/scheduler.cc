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
  // The first motion not yet taken into a batch; guarded by the scheduler's
  // mu_.
  int next_index = 0;
  // Set by Cancel or a failure; read by the delivery thread before it
  // delivers motions.
  std::atomic<bool> cancelled{false};
};

struct BatchScheduler::Delivery {
  std::shared_ptr<Job> job;
  std::vector<Motion> motions;  // delivered if `failure` is OK
  absl::Status failure;
  bool last = false;  // the job's last motions: forget it afterwards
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
  const int count = job->spec.count;
  absl::MutexLock lock(&mu_);
  if (stopping_) {
    return absl::UnavailableError("the server is shutting down");
  }
  if (count > options_.max_queued_motions - queued_motions_) {
    return absl::ResourceExhaustedError(
        absl::StrCat("queue full: ", queued_motions_, " motions queued, ",
                     count, " more would pass the limit of ",
                     options_.max_queued_motions, "; retry later"));
  }
  job->id = next_id_++;
  const bool was_empty = queue_.empty();
  queue_.push_back(job);
  queued_by_id_[job->id] = std::prev(queue_.end());
  queued_motions_ += count;
  PublishQueuedLocked();
  // The batcher waits for a full batch or the head's delay; it only needs
  // waking when either may have changed.
  if (was_empty || queued_motions_ >= options_.max_batch_size) {
    work_available_.Signal();
  }
  return job->id;
}

bool BatchScheduler::Cancel(JobId id) {
  absl::MutexLock lock(&mu_);
  auto queued = queued_by_id_.find(id);
  if (queued != queued_by_id_.end()) {
    (*queued->second)->cancelled.store(true, std::memory_order_release);
    RemoveLocked(id);
    return true;
  }
  auto running = running_.find(id);
  if (running != running_.end()) {
    running->second->cancelled.store(true, std::memory_order_release);
    return true;
  }
  return false;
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
    std::vector<JobId> finished;
    for (Delivery& delivery : work) {
      Job& job = *delivery.job;
      if (!delivery.failure.ok()) {
        job.spec.sink->OnGenerationFailed(delivery.failure);
      } else if (!job.cancelled.load(std::memory_order_acquire)) {
        job.spec.sink->OnMotions(std::move(delivery.motions));
      }
      if (delivery.last) finished.push_back(job.id);
    }
    if (!finished.empty()) {
      absl::MutexLock lock(&mu_);
      for (JobId id : finished) running_.erase(id);
    }
  }
}

int BatchScheduler::queued_motions() const {
  absl::MutexLock lock(&mu_);
  return queued_motions_;
}

void BatchScheduler::RemoveLocked(JobId id) {
  auto it = queued_by_id_.find(id);
  if (it == queued_by_id_.end()) return;
  const Job& job = **it->second;
  queued_motions_ -= job.spec.count - job.next_index;
  queue_.erase(it->second);
  queued_by_id_.erase(it);
  PublishQueuedLocked();
}

void BatchScheduler::PublishQueuedLocked() {
  if (metrics_ != nullptr) metrics_->SetQueuedMotions(queued_motions_);
}

int BatchScheduler::CountQueuedFor(const LoadedModel* model, int limit) const {
  int count = 0;
  for (const std::shared_ptr<Job>& job : queue_) {
    if (job->spec.model.get() != model) continue;
    count += job->spec.count - job->next_index;
    if (count >= limit) break;
  }
  return count;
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
      RemoveLocked(job->id);
      expired->push_back(std::move(job));
      continue;
    }
    if (model == nullptr) model = job->spec.model.get();
    if (job->spec.model.get() != model) continue;
    const int take = std::min(space, job->spec.count - job->next_index);
    Slice slice{job, job->next_index, take, false};
    space -= take;
    job->next_index += take;
    queued_motions_ -= take;
    if (job->next_index == job->spec.count) {
      slice.last = true;
      queue_.erase(queued_by_id_[job->id]);
      queued_by_id_.erase(job->id);
      running_[job->id] = job;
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
    bool stop = false;
    {
      absl::MutexLock lock(&mu_);
      while (true) {
        while (!stopping_ && queue_.empty()) work_available_.Wait(&mu_);
        if (stopping_) break;
        const Job& head = *queue_.front();
        const absl::Time fire = head.enqueued_at + options_.max_batch_delay;
        const absl::Time now = absl::Now();
        if (now >= fire || now >= head.spec.deadline ||
            CountQueuedFor(head.spec.model.get(), options_.max_batch_size) >=
                options_.max_batch_size) {
          break;
        }
        work_available_.WaitWithDeadline(&mu_,
                                         std::min(fire, head.spec.deadline));
      }
      if (stopping_) {
        stop = true;
        for (std::shared_ptr<Job>& job : queue_) {
          job->cancelled.store(true, std::memory_order_release);
          refused.push_back(std::move(job));
        }
        queue_.clear();
        queued_by_id_.clear();
        queued_motions_ = 0;
        PublishQueuedLocked();
      } else {
        TakeBatch(absl::Now(), &batch, &expired);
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
        RemoveLocked(job.id);
        failed.push_back(
            Delivery{slice.job,
                     {},
                     absl::InternalError(absl::StrCat(
                         "the model failed: ", motions.status().message())),
                     false});
      }
      for (const Slice& slice : batch) {
        if (slice.last) running_.erase(slice.job->id);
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
        absl::OkStatus(), slice.last});
  }
  Post(std::move(deliveries));
}

}  // namespace mugl::server
