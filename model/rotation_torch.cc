#include "model/rotation_torch.h"

#include <ATen/ATen.h>

#include "motion/rotation.h"

namespace mugl {

at::Tensor Rot6dToRotmatTorch(const at::Tensor& x) {
  TORCH_CHECK(x.dim() >= 1 && x.size(-1) == 6,
              "Rot6dToRotmatTorch: expected (..., 6), got ", x.sizes());
  std::vector<int64_t> shape(x.sizes().begin(), x.sizes().end() - 1);
  shape.push_back(3);
  shape.push_back(2);
  const at::Tensor m = x.reshape(shape);
  const at::Tensor a1 = m.select(-1, 0);
  const at::Tensor a2 = m.select(-1, 1);
  const at::Tensor b1 =
      a1 / at::linalg_vector_norm(a1, 2, {-1}, /*keepdim=*/true)
               .clamp_min(kRot6dEps);
  const at::Tensor u = a2 - (b1 * a2).sum(-1, /*keepdim=*/true) * b1;
  const at::Tensor b2 =
      u /
      at::linalg_vector_norm(u, 2, {-1}, /*keepdim=*/true).clamp_min(kRot6dEps);
  const at::Tensor b3 = at::linalg_cross(b1, b2, -1);
  return at::stack({b1, b2, b3}, -1);
}

}  // namespace mugl
