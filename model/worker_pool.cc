#include "model/worker_pool.h"

#include <algorithm>

namespace mugl {

WorkerPool::WorkerPool(int threads) {
  for (int i = 1; i < std::max(1, threads); ++i) {
    workers_.emplace_back([this] { WorkerLoop(); });
  }
}

WorkerPool::~WorkerPool() {
  {
    absl::MutexLock lock(&mutex_);
    stopping_ = true;
  }
  for (std::thread& worker : workers_) worker.join();
}

void WorkerPool::ParallelFor(int chunks, const std::function<void(int)>& fn) {
  if (chunks <= 0) return;
  if (workers_.empty() || chunks == 1) {
    for (int i = 0; i < chunks; ++i) fn(i);
    return;
  }
  absl::MutexLock call_lock(&call_mutex_);
  {
    absl::MutexLock lock(&mutex_);
    fn_ = &fn;
    chunks_ = chunks;
    next_chunk_ = 0;
    unfinished_ = chunks;
    ++generation_;
  }
  RunChunks();
  absl::MutexLock lock(&mutex_);
  mutex_.Await(absl::Condition(
      +[](int* unfinished) { return *unfinished == 0; }, &unfinished_));
  fn_ = nullptr;
}

void WorkerPool::RunChunks() {
  while (true) {
    const std::function<void(int)>* fn;
    int chunk;
    {
      absl::MutexLock lock(&mutex_);
      if (fn_ == nullptr || next_chunk_ >= chunks_) return;
      fn = fn_;
      chunk = next_chunk_++;
    }
    (*fn)(chunk);
    absl::MutexLock lock(&mutex_);
    --unfinished_;
  }
}

void WorkerPool::WorkerLoop() {
  uint64_t seen = 0;
  while (true) {
    {
      absl::MutexLock lock(&mutex_);
      auto has_work = [this, &seen]() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mutex_) {
        return stopping_ ||
               (generation_ != seen && fn_ != nullptr && next_chunk_ < chunks_);
      };
      mutex_.Await(absl::Condition(&has_work));
      if (stopping_) return;
      seen = generation_;
    }
    RunChunks();
  }
}

}  // namespace mugl
