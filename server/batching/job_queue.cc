#include "server/batching/job_queue.h"

#include <algorithm>
#include <cstdint>
#include <utility>

#include "absl/container/flat_hash_map.h"
#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace mugl::server {

absl::StatusOr<JobId> JobQueue::Add(const std::shared_ptr<QueuedJob>& job) {
  const int count = job->spec.request.count;
  if (count > limits_.max_queued_motions - outstanding_motions_) {
    return absl::ResourceExhaustedError(
        absl::StrCat("queue full: ", outstanding_motions_,
                     " motions queued or not yet sent, ", count,
                     " more would pass the limit of ",
                     limits_.max_queued_motions, "; retry later"));
  }
  job->id = next_id_++;
  queue_.push_back(job);
  queued_by_id_[job->id] = std::prev(queue_.end());
  live_[job->id] = job;
  queued_motions_ += count;
  outstanding_motions_ += count;
  return job->id;
}

bool JobQueue::Drop(JobId id) {
  auto live = live_.find(id);
  if (live == live_.end()) return false;
  Forget(live);
  return true;
}

void JobQueue::Forget(LiveJobs::iterator live) {
  QueuedJob& job = *live->second;
  job.cancelled.store(true, std::memory_order_release);
  auto queued = queued_by_id_.find(job.id);
  if (queued != queued_by_id_.end()) {
    queued_motions_ -= job.spec.request.count - job.next_index;
    queue_.erase(queued->second);
    queued_by_id_.erase(queued);
  }
  outstanding_motions_ -= job.spec.request.count - job.consumed;
  live_.erase(live);  // may free `job`
}

bool JobQueue::Consume(JobId id, int motions, absl::Time now) {
  auto live = live_.find(id);
  if (live == live_.end() || motions <= 0) return false;
  QueuedJob& job = *live->second;
  const bool was_blocked = Takeable(job) == 0;
  motions = std::min(motions, job.next_index - job.consumed);
  job.consumed += motions;
  job.last_progress = now;
  outstanding_motions_ -= motions;
  if (job.consumed == job.spec.request.count) {
    live_.erase(live);
    return false;
  }
  return was_blocked && job.next_index < job.spec.request.count;
}

int JobQueue::Takeable(const QueuedJob& job) const {
  const int remaining = job.spec.request.count - job.next_index;
  if (!job.spec.flow_controlled) return remaining;
  const int ahead = job.next_index - job.consumed;
  return std::max(
      0, std::min(remaining, limits_.max_motions_ahead_per_call - ahead));
}

int JobQueue::CountTakeableFor(const LoadedModel* model, int limit) const {
  int count = 0;
  for (const std::shared_ptr<QueuedJob>& job : queue_) {
    if (job->spec.model.get() != model) continue;
    count += Takeable(*job);
    if (count >= limit) break;
  }
  return count;
}

const QueuedJob* JobQueue::OldestTakeable() const {
  for (const std::shared_ptr<QueuedJob>& job : queue_) {
    if (Takeable(*job) > 0) return job.get();
  }
  return nullptr;
}

TakenBatch JobQueue::TakeBatch(absl::Time now) {
  TakenBatch taken;
  taken.expired = DropExpired(now);
  // The batch is of the oldest takeable job's model.
  const LoadedModel* model = nullptr;
  for (const std::shared_ptr<QueuedJob>& job : queue_) {
    if (Takeable(*job) > 0) {
      model = job->spec.model.get();
      break;
    }
  }
  if (model == nullptr) return taken;
  // Share groups with takeable work of that model: a job is its own group
  // unless it names one (a timeline's candidate requests share one).
  const auto group_of = [](const QueuedJob& job) {
    return job.spec.share_group != 0 ? job.spec.share_group
                                     : (uint64_t{1} << 63) | job.id;
  };
  absl::flat_hash_map<uint64_t, int> group_taken;
  for (const std::shared_ptr<QueuedJob>& job : queue_) {
    if (job->spec.model.get() == model && Takeable(*job) > 0) {
      group_taken.emplace(group_of(*job), 0);
    }
  }
  const int groups = static_cast<int>(group_taken.size());
  const int quota = (limits_.max_batch_size + groups - 1) / groups;
  // Pass 1: every group up to its equal share of the batch, oldest job
  // first; pass 2: what is left of the batch, oldest job first (a batch is
  // never smaller for the fairness).
  absl::flat_hash_map<JobId, int> take_of;
  int space = limits_.max_batch_size;
  for (int pass = 0; pass < 2 && space > 0; ++pass) {
    for (const std::shared_ptr<QueuedJob>& job : queue_) {
      if (space == 0) break;
      if (job->spec.model.get() != model) continue;
      int& taken_from_job = take_of[job->id];
      int take = std::min(space, Takeable(*job) - taken_from_job);
      if (pass == 0) {
        take = std::min(take, quota - group_taken[group_of(*job)]);
      }
      if (take <= 0) continue;
      taken_from_job += take;
      group_taken[group_of(*job)] += take;
      space -= take;
    }
  }
  for (auto it = queue_.begin(); it != queue_.end();) {
    QueuedJob& job = **it;
    const auto found = take_of.find(job.id);
    const int take = found == take_of.end() ? 0 : found->second;
    if (take == 0) {
      ++it;
      continue;
    }
    taken.slices.push_back(BatchSlice{*it, job.next_index, take});
    job.next_index += take;
    job.last_progress = now;
    queued_motions_ -= take;
    if (job.next_index == job.spec.request.count) {
      queued_by_id_.erase(job.id);
      it = queue_.erase(it);
    } else {
      ++it;
    }
  }
  return taken;
}

std::vector<std::shared_ptr<QueuedJob>> JobQueue::DropExpired(absl::Time now) {
  std::vector<std::shared_ptr<QueuedJob>> expired;
  for (auto it = queue_.begin(); it != queue_.end();) {
    std::shared_ptr<QueuedJob> job = *it++;  // `job` leaves the queue below
    if (job->spec.deadline <= now) {
      Drop(job->id);
      expired.push_back(std::move(job));
    }
  }
  return expired;
}

std::vector<std::shared_ptr<QueuedJob>> JobQueue::DropStalled(absl::Time now) {
  std::vector<std::shared_ptr<QueuedJob>> stalled;
  for (const auto& [id, job] : live_) {
    if (job->spec.flow_controlled && job->next_index > job->consumed &&
        now - job->last_progress >= limits_.stall_timeout) {
      stalled.push_back(job);
    }
  }
  for (const std::shared_ptr<QueuedJob>& job : stalled) Drop(job->id);
  return stalled;
}

std::vector<std::shared_ptr<QueuedJob>> JobQueue::DrainQueued() {
  std::vector<std::shared_ptr<QueuedJob>> drained(queue_.begin(), queue_.end());
  for (const std::shared_ptr<QueuedJob>& job : drained) Drop(job->id);
  return drained;
}

}  // namespace mugl::server
