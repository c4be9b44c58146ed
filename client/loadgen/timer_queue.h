// A thread that runs callbacks at given times, in time order: the load
// generator's retry backoffs. Callbacks run on the queue's thread and must
// not block for long.
//
// Who may call it: the load runner, from any thread. Thread-safe.
#ifndef MUGL_CLIENT_LOADGEN_TIMER_QUEUE_H_
#define MUGL_CLIENT_LOADGEN_TIMER_QUEUE_H_

#include <cstdint>
#include <functional>
#include <queue>
#include <thread>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"

namespace mugl::loadgen {

class TimerQueue {
 public:
  TimerQueue();
  // Runs every callback still pending (at its time), then joins the thread.
  ~TimerQueue();
  TimerQueue(const TimerQueue&) = delete;
  TimerQueue& operator=(const TimerQueue&) = delete;

  void Schedule(absl::Time when, std::function<void()> callback);

 private:
  struct Entry {
    absl::Time when;
    uint64_t order;  // ties run in scheduling order
    std::function<void()> callback;
    bool operator>(const Entry& other) const {
      return when != other.when ? when > other.when : order > other.order;
    }
  };

  void Loop();

  absl::Mutex mu_;
  absl::CondVar changed_;  // an entry was added, or stopping_ set
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> entries_
      ABSL_GUARDED_BY(mu_);
  uint64_t next_order_ ABSL_GUARDED_BY(mu_) = 0;
  bool stopping_ ABSL_GUARDED_BY(mu_) = false;
  std::thread thread_;
};

}  // namespace mugl::loadgen

#endif  // MUGL_CLIENT_LOADGEN_TIMER_QUEUE_H_
