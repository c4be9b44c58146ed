// A few worker threads that run tasks in the order they were posted: where
// the core does work too long for a gRPC, I/O or scheduler delivery thread
// (composing a timeline, several milliseconds). The server owns one
// (ServingDependencies::background); its destructor runs what is queued, then
// joins.
//
// Who may call it: the server (construction), the core's calls (Post).
// Thread-safe.
#ifndef MUGL_SERVER_CORE_TASK_POOL_H_
#define MUGL_SERVER_CORE_TASK_POOL_H_

#include <deque>
#include <functional>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"

namespace mugl::server {

class TaskPool {
 public:
  // `threads` >= 1.
  explicit TaskPool(int threads);
  // Runs every task already posted, then joins the threads.
  ~TaskPool();
  TaskPool(const TaskPool&) = delete;
  TaskPool& operator=(const TaskPool&) = delete;

  // Runs `task` on a pool thread. Tasks must not throw.
  void Post(std::function<void()> task) ABSL_LOCKS_EXCLUDED(mu_);

 private:
  void Loop() ABSL_LOCKS_EXCLUDED(mu_);
  bool HasWorkOrStopping() const ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);

  absl::Mutex mu_;
  std::deque<std::function<void()>> tasks_ ABSL_GUARDED_BY(mu_);
  bool stopping_ ABSL_GUARDED_BY(mu_) = false;
  std::vector<std::thread> threads_;
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_CORE_TASK_POOL_H_
