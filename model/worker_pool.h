// A small fixed pool of worker threads that runs the chunks of one parallel
// loop at a time; the calling thread works too. The fast generation path uses
// it instead of OpenMP so that idle workers sleep rather than spin (the server
// shares its cores with gRPC's threads) and so that the split of work is
// deterministic.
//
// Thread-safe: ParallelFor may be called from any thread; calls from several
// threads at once run one after the other.
#ifndef MUGL_MODEL_WORKER_POOL_H_
#define MUGL_MODEL_WORKER_POOL_H_

#include <functional>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"

namespace mugl {

class WorkerPool {
 public:
  // `threads` >= 1 is the total parallelism, the caller included.
  explicit WorkerPool(int threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }

  // Runs fn(0) .. fn(chunks - 1), each exactly once, across the pool, and
  // returns when all have finished. fn must not throw.
  void ParallelFor(int chunks, const std::function<void(int)>& fn)
      ABSL_LOCKS_EXCLUDED(call_mutex_, mutex_);

 private:
  void WorkerLoop() ABSL_LOCKS_EXCLUDED(mutex_);
  // Takes and runs chunks of the current loop until none are left.
  void RunChunks() ABSL_LOCKS_EXCLUDED(mutex_);

  absl::Mutex call_mutex_;  // one loop at a time
  absl::Mutex mutex_;
  const std::function<void(int)>* fn_ ABSL_GUARDED_BY(mutex_) = nullptr;
  int chunks_ ABSL_GUARDED_BY(mutex_) = 0;
  int next_chunk_ ABSL_GUARDED_BY(mutex_) = 0;
  int unfinished_ ABSL_GUARDED_BY(mutex_) = 0;
  uint64_t generation_ ABSL_GUARDED_BY(mutex_) = 0;
  bool stopping_ ABSL_GUARDED_BY(mutex_) = false;
  std::vector<std::thread> workers_;
};

}  // namespace mugl

#endif  // MUGL_MODEL_WORKER_POOL_H_
