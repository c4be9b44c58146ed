// The pose terms of the training loss (loss.h) as one LibTorch autograd
// node: L_3d, L_6d and L_leg of a batch in one pass over its frames, and
// their gradients in one more, instead of a dozen tensor operations and
// their backward passes over the (B, 64, 288) rotations. The same values
// as the published formulas (masked L1 means, sum(|e| m) / (sum(m) +
// 1e-7)); partial sums are per sample, in double, added in sample order,
// so the result does not depend on the thread count. The gradient of |e|
// at e = 0 is 0, as LibTorch's.
//
// The normalisers (mask sums and the batch size) are parameters, so that a
// data-parallel step can give every rank the whole batch's (its loss is
// then its share of the global loss); loss.h's LocalLossDenominators gives
// a single process's.
//
// Who may call it: the loss, benchmarks and tests. Thread-safe; uses
// LibTorch's intra-op threads over samples. Throws c10::Error on bad
// shapes.
#ifndef MUGL_TRAIN_POSE_LOSS_H_
#define MUGL_TRAIN_POSE_LOSS_H_

#include <torch/torch.h>

#include <vector>

namespace mugl {

struct PoseLossNormalizers {
  double mask_p1 = 0;  // sum of person 1's position mask
  double mask_p2 = 0;  // sum of person 2's position mask
  double batch = 0;    // number of samples (L_leg is a mean over them)
};

// rot6d (B, T, 288) and positions (B, T, 144), differentiable; their
// targets, mask (B, T, 144) (each entry covers one position and two 6-D
// numbers), leg_weight (B) (1 for leg classes, 0 otherwise), leg_joints
// (joint indices of one person, 0..23, applied to both). Returns (3):
// L_3d (person 1's and person 2's masked means, summed), L_6d, L_leg.
torch::Tensor PoseLossTerms(
    const torch::Tensor& rot6d, const torch::Tensor& positions,
    const torch::Tensor& target_rot6d, const torch::Tensor& target_positions,
    const torch::Tensor& mask, const torch::Tensor& leg_weight,
    const std::vector<int>& leg_joints, const PoseLossNormalizers& normalizers);

}  // namespace mugl

#endif  // MUGL_TRAIN_POSE_LOSS_H_
