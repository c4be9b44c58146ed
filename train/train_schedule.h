// The published training schedules, as pure functions: the cyclical KL
// weight within an epoch (Fu et al. 2019, as the published trainer's
// frange_cycle_linear computes it) and the step learning-rate schedule
// (StepLR stepped once after every epoch e > decay_after).
// Any code may call them; thread-safe.
#ifndef MUGL_TRAIN_TRAIN_SCHEDULE_H_
#define MUGL_TRAIN_TRAIN_SCHEDULE_H_

#include <vector>

namespace mugl {

struct KlSchedule {
  double start = 0.0;
  double stop = 0.1;
  int cycles = 8;
  double ratio = 0.6;  // fraction of each cycle spent rising
};

// The KL weight of each of the `steps` steps of one epoch: `stop` everywhere,
// except that cycle c (of length steps / cycles) rises linearly from `start`
// by (stop - start) / (period * ratio) per step for as long as the value
// stays <= stop. Matches the published frange_cycle_linear exactly
// (including its float accumulation and truncation of step positions).
std::vector<double> CyclicalKlWeights(int steps, const KlSchedule& schedule);

struct LrSchedule {
  double base = 0.015;
  int decay_after = 20;  // the scheduler steps after each epoch e > this
  int step_size = 10;    // it halves every step_size scheduler steps
  double gamma = 0.5;
};

// Learning rate of (0-based) epoch `epoch`: base * gamma ^ floor(s /
// step_size), s = max(0, epoch - decay_after - 1) scheduler steps so far.
double LearningRate(int epoch, const LrSchedule& schedule);

// The linear warm-up's factor for (0-based) global step `global_step`:
// min(1, (global_step + 1) / warmup_steps); 1 when warmup_steps <= 0.
double WarmupFactor(long long global_step, int warmup_steps);

}  // namespace mugl

#endif  // MUGL_TRAIN_TRAIN_SCHEDULE_H_
