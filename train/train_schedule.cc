#include "train/train_schedule.h"

#include <algorithm>
#include <cmath>

namespace mugl {

std::vector<double> CyclicalKlWeights(int steps, const KlSchedule& s) {
  std::vector<double> weights(std::max(0, steps), s.stop);
  if (steps <= 0 || s.cycles <= 0) return weights;
  const double period = static_cast<double>(steps) / s.cycles;
  const double increment = (s.stop - s.start) / (period * s.ratio);
  for (int c = 0; c < s.cycles; ++c) {
    double v = s.start;
    for (int i = 0; v <= s.stop; ++i) {
      const int at = static_cast<int>(i + c * period);
      if (at >= steps) break;
      weights[at] = v;
      v += increment;
      if (increment <= 0) break;  // a flat schedule: one value per cycle
    }
  }
  return weights;
}

double LearningRate(int epoch, const LrSchedule& s) {
  const int steps = std::max(0, epoch - s.decay_after - 1);
  const int halvings = s.step_size > 0 ? steps / s.step_size : 0;
  return s.base * std::pow(s.gamma, halvings);
}

double WarmupFactor(long long global_step, int warmup_steps) {
  if (warmup_steps <= 0 || global_step + 1 >= warmup_steps) return 1.0;
  return static_cast<double>(global_step + 1) / warmup_steps;
}

}  // namespace mugl
