// Forward kinematics on LibTorch tensors (see kinematics.h for the convention).
// LibTorch versions (differentiable, batched) for the plain path, training
// and tests. Thread-safe; they throw c10::Error on bad shapes, so callers
// that return a Status wrap them in RunTorchGuarded (model/torch_guard.h).
#ifndef MUGL_MODEL_KINEMATICS_TORCH_H_
#define MUGL_MODEL_KINEMATICS_TORCH_H_

#include <ATen/core/Tensor.h>

#include <vector>

namespace mugl {

// Batched, differentiable forward kinematics, equivalent to the published
// batch_rigid_transform's joint output: rotmats (N, J, 3, 3) local rotations,
// rest_pose (J, 3) or (N, J, 3), parents as for MakeSkeleton; returns the
// (N, J, 3) joint positions. Differentiable in rotmats and rest_pose. Throws
// c10::Error on mismatched shapes or invalid parents. (at::Tensor is
// torch::Tensor.)
at::Tensor ForwardKinematicsTorch(const at::Tensor& rotmats,
                                  const at::Tensor& rest_pose,
                                  const std::vector<int>& parents);

}  // namespace mugl

#endif  // MUGL_MODEL_KINEMATICS_TORCH_H_
