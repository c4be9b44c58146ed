#include "train/stage_timer.h"

namespace mugl {
namespace {
thread_local StageTimes* current_times = nullptr;
}  // namespace

StageTimesScope::StageTimesScope(StageTimes* times) : previous_(current_times) {
  current_times = times;
}

StageTimesScope::~StageTimesScope() { current_times = previous_; }

ScopedStageTimer::ScopedStageTimer(const char* name)
    : name_(name), times_(current_times) {
  if (times_ != nullptr) start_ = std::chrono::steady_clock::now();
}

ScopedStageTimer::~ScopedStageTimer() {
  if (times_ == nullptr) return;
  const double ms = std::chrono::duration<double, std::milli>(
                        std::chrono::steady_clock::now() - start_)
                        .count();
  times_->stages.emplace_back(name_, ms);
}

}  // namespace mugl
