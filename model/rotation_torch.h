// The 6-D to rotation-matrix map on LibTorch tensors (see rotation.h).
// LibTorch versions (differentiable, batched) for the plain path, training
// and tests. Thread-safe; they throw c10::Error on bad shapes, so callers
// that return a Status wrap them in RunTorchGuarded (model/torch_guard.h).
#ifndef MUGL_MODEL_ROTATION_TORCH_H_
#define MUGL_MODEL_ROTATION_TORCH_H_

#include <ATen/core/Tensor.h>

#include <vector>

namespace mugl {

// Batched, differentiable Rot6dToRotmat: (..., 6) float tensor to (..., 3, 3).
// Same formula and eps. Throws c10::Error if the last dimension is not 6.
// (at::Tensor is torch::Tensor.)
at::Tensor Rot6dToRotmatTorch(const at::Tensor& x);

}  // namespace mugl

#endif  // MUGL_MODEL_ROTATION_TORCH_H_
