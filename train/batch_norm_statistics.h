// Precise BatchNorm statistics: replaces the running mean and variance of
// every BatchNorm2d in a module with their plain average over a number of
// training-mode forward passes, instead of the exponential average (momentum
// 0.1, about the last ten batches) that training leaves behind.
//
// The generator normalises with the running statistics, so at the end of a
// run they decide what is generated as much as the weights do; the last ten
// batches' average moves from one checkpoint to the next even when the
// weights hardly change (docs/training.md, "What the hour-long runs
// showed"). Batch k of the pass is given momentum 1 / (k + 1) after the
// statistics are reset, which is torch's cumulative moving average
// (BatchNorm with momentum None): running_mean ends as the mean of the
// batches' means, running_var as the mean of their unbiased variances.
//
// Who may call it: the trainer (train/trainer.cc, --precise-bn-batches) and
// tests. Not synchronised: one thread, the module not used elsewhere
// meanwhile. Exceptions from `forward_batch` (LibTorch's c10::Error, a
// failed all-reduce) propagate: callers wrap the call in RunTorchGuarded.
#ifndef MUGL_TRAIN_BATCH_NORM_STATISTICS_H_
#define MUGL_TRAIN_BATCH_NORM_STATISTICS_H_

#include <torch/torch.h>

#include <functional>

namespace mugl {

// Resets every BatchNorm2d of `module` (its running statistics and
// num_batches_tracked), then calls forward_batch(k) for k = 0..batches-1,
// which must run the module in training mode on batch k (gradients are not
// needed: the caller may hold a NoGradGuard); each BatchNorm2d's momentum is
// 1 / (k + 1) during call k and restored afterwards, also if forward_batch
// throws. Returns the number of BatchNorm2d layers. batches < 1 does nothing.
int EstimateBatchNormStatistics(torch::nn::Module& module, int batches,
                                const std::function<void(int)>& forward_batch);

}  // namespace mugl

#endif  // MUGL_TRAIN_BATCH_NORM_STATISTICS_H_
