// Synchronised BatchNorm for data-parallel training: in training mode a
// BatchNorm2d normalises with the statistics of the whole global batch, not
// of one rank's shard, and every rank updates its running statistics with
// the same global values, so W ranks with B/W samples each compute what one
// process computes with B.
//
// Per channel, each rank's sample count, sum and sum of squares (in double)
// are summed over the ranks by one autograd-aware all-reduce (its backward
// is the all-reduce of the gradient), then mean and biased variance of the
// global batch normalise, and running_mean / running_var are updated as
// torch's batch_norm does (momentum, unbiased variance N / (N - 1) with the
// global N). num_batches_tracked is the caller's (train_forward.cc's Norm).
//
// Who may call it: train_forward.cc (its Norm, when given a BatchNormSync),
// tests. Not synchronised: the ranks must call it in the same order. The
// BatchNormSync implementation throws to report a failed all-reduce; errors
// surface as exceptions from forward or backward (wrap in RunTorchGuarded).
#ifndef MUGL_TRAIN_SYNC_BATCH_NORM_H_
#define MUGL_TRAIN_SYNC_BATCH_NORM_H_

#include <torch/torch.h>

namespace mugl {

// The collective a synchronised BatchNorm needs.
class BatchNormSync {
 public:
  virtual ~BatchNormSync() = default;
  // In place: the sum of `t` (contiguous double) over every rank. Throws
  // (std::runtime_error) if the collective fails.
  virtual void AllReduceSum(torch::Tensor& t) = 0;
};

// The sum over ranks of `x`, differentiable: its backward sums the
// gradient over ranks too.
torch::Tensor AllReduceSumAutograd(const torch::Tensor& x, BatchNormSync& sync);

// BatchNorm2d's forward in training mode over the global batch (see above);
// x (N, C, ...) float, the channels on axis 1 (train_forward.cc's layouts:
// (N, C, H, W), (1, C, M)). Updates bn's running_mean and running_var.
torch::Tensor SyncBatchNorm2d(torch::nn::BatchNorm2dImpl& bn,
                              const torch::Tensor& x, BatchNormSync& sync);

}  // namespace mugl

#endif  // MUGL_TRAIN_SYNC_BATCH_NORM_H_
