// Forward kinematics for training, from 6-D rotations: the same function as
// ForwardKinematicsTorch(Rot6dToRotmatTorch(x)) (kinematics_torch.h,
// rotation_torch.h: Gram-Schmidt with eps 1e-6, then the chain) with the
// rest pose held fixed (no gradient to it), as one LibTorch autograd node
// with a hand-written backward pass. A batch of 100 training samples is
// 307,200 joints; as tensor operations it costs hundreds of passes over
// them, here one loop forward and one backward (the backward recomputes
// the matrices from the saved input instead of keeping them).
//
// Who may call it: the loss, benchmarks and tests. Thread-safe; uses
// LibTorch's intra-op threads over frames. Throws c10::Error on bad shapes.
#ifndef MUGL_TRAIN_TRAIN_KINEMATICS_H_
#define MUGL_TRAIN_TRAIN_KINEMATICS_H_

#include <torch/torch.h>

#include <vector>

namespace mugl {

// rot6d (B, T, P * J * 6), float or double, differentiable: each frame's P
// people, each J joints of 6 numbers, joint-major; rest_pose (B, P * J * 3)
// (a constant: each sample's rest joints for every frame); parents as for
// MakeSkeleton (J of them). Returns (B, T, P * J * 3) joint positions.
torch::Tensor Rot6dForwardKinematics(const torch::Tensor& rot6d,
                                     const torch::Tensor& rest_pose,
                                     const std::vector<int>& parents);

}  // namespace mugl

#endif  // MUGL_TRAIN_TRAIN_KINEMATICS_H_
