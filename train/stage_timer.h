// Wall-clock timing of the stages of a training step, for the per-stage
// profile (bench/train_profile.cc). Code marks a stage with a
// ScopedStageTimer; it records only while a StageTimesScope is active on the
// same thread, and costs one thread-local read otherwise.
//
// Who may call it: training code (marking stages), benchmarks (collecting).
// Each thread has its own active StageTimes; a StageTimes is not shared.
#ifndef MUGL_TRAIN_STAGE_TIMER_H_
#define MUGL_TRAIN_STAGE_TIMER_H_

#include <chrono>
#include <string>
#include <utility>
#include <vector>

namespace mugl {

struct StageTimes {
  // (stage, milliseconds), in the order the stages ended; nested stages
  // appear before the stage that contains them.
  std::vector<std::pair<std::string, double>> stages;
};

// Makes `times` the calling thread's collector while it lives.
class StageTimesScope {
 public:
  explicit StageTimesScope(StageTimes* times);
  ~StageTimesScope();
  StageTimesScope(const StageTimesScope&) = delete;
  StageTimesScope& operator=(const StageTimesScope&) = delete;

 private:
  StageTimes* previous_;
};

class ScopedStageTimer {
 public:
  // `name` must outlive the timer (a string literal).
  explicit ScopedStageTimer(const char* name);
  ~ScopedStageTimer();
  ScopedStageTimer(const ScopedStageTimer&) = delete;
  ScopedStageTimer& operator=(const ScopedStageTimer&) = delete;

 private:
  const char* name_;
  StageTimes* times_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace mugl

#endif  // MUGL_TRAIN_STAGE_TIMER_H_
