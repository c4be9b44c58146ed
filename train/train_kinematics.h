// Forward kinematics for training: the same function as
// ForwardKinematicsTorch (kinematics_torch.h) with the rest pose held fixed
// (no gradient to it), as one LibTorch autograd node with a hand-written
// backward pass, so a batch of thousands of frames costs two loops over the
// frames instead of hundreds of small tensor operations.
//
// Who may call it: the loss, benchmarks and tests. Thread-safe; uses
// LibTorch's intra-op threads over frames. Throws c10::Error on bad shapes.
#ifndef MUGL_TRAIN_TRAIN_KINEMATICS_H_
#define MUGL_TRAIN_TRAIN_KINEMATICS_H_

#include <torch/torch.h>

#include <vector>

namespace mugl {

// rotmats (N, J, 3, 3) float, differentiable; rest_pose (N, J, 3) float
// (treated as a constant); parents as for MakeSkeleton. Returns (N, J, 3).
torch::Tensor FastForwardKinematics(const torch::Tensor& rotmats,
                                    const torch::Tensor& rest_pose,
                                    const std::vector<int>& parents);

}  // namespace mugl

#endif  // MUGL_TRAIN_TRAIN_KINEMATICS_H_
