// The order in which one training epoch visits the samples: a permutation of
// the data, or, with class balancing, of the data oversampled so that every
// class present appears as often as the largest one (the published
// pipeline oversampled its rare leg classes the same way, in its data
// preparation). A pure function of (labels, seed, epoch); thread-safe.
#ifndef MUGL_TRAIN_TRAIN_SAMPLER_H_
#define MUGL_TRAIN_TRAIN_SAMPLER_H_

#include <cstdint>
#include <vector>

namespace mugl {

enum class Balance {
  kNone,        // each sample once per epoch
  kOversample,  // each class max_count times per epoch: full repeats of the
                // class, the remainder drawn without replacement
};

std::vector<int64_t> EpochOrder(const std::vector<int>& labels, Balance balance,
                                uint64_t seed, int epoch);

}  // namespace mugl

#endif  // MUGL_TRAIN_TRAIN_SAMPLER_H_
