#include "client/loadgen/timer_queue.h"

#include <utility>

#include "absl/time/clock.h"

namespace mugl::loadgen {

TimerQueue::TimerQueue() : thread_([this] { Loop(); }) {}

TimerQueue::~TimerQueue() {
  {
    absl::MutexLock lock(&mu_);
    stopping_ = true;
    changed_.Signal();
  }
  thread_.join();
}

void TimerQueue::Schedule(absl::Time when, std::function<void()> callback) {
  absl::MutexLock lock(&mu_);
  entries_.push(Entry{when, next_order_++, std::move(callback)});
  changed_.Signal();
}

void TimerQueue::Loop() {
  while (true) {
    std::function<void()> callback;
    {
      absl::MutexLock lock(&mu_);
      while (true) {
        if (entries_.empty()) {
          if (stopping_) return;
          changed_.Wait(&mu_);
          continue;
        }
        if (absl::Now() >= entries_.top().when) break;
        // Wakes at the head's time, or earlier for a new entry.
        changed_.WaitWithDeadline(&mu_, entries_.top().when);
      }
      callback = entries_.top().callback;
      entries_.pop();
    }
    callback();
  }
}

}  // namespace mugl::loadgen
