#include "model/kinematics_torch.h"

#include <ATen/ATen.h>

#include <vector>

#include "model/rotation_torch.h"

namespace mugl {

at::Tensor ForwardKinematicsTorch(const at::Tensor& rotmats,
                                  const at::Tensor& rest_pose,
                                  const std::vector<int>& parents) {
  TORCH_CHECK(
      rotmats.dim() == 4 && rotmats.size(2) == 3 && rotmats.size(3) == 3,
      "ForwardKinematicsTorch: rotmats must be (N, J, 3, 3), got ",
      rotmats.sizes());
  const int64_t n = rotmats.size(0);
  const int64_t num_joints = rotmats.size(1);
  TORCH_CHECK(static_cast<int64_t>(parents.size()) == num_joints,
              "ForwardKinematicsTorch: ", parents.size(), " parents for ",
              num_joints, " joints");
  TORCH_CHECK(num_joints >= 1 && parents[0] == -1,
              "ForwardKinematicsTorch: parents[0] must be -1");
  for (int64_t j = 1; j < num_joints; ++j) {
    TORCH_CHECK(parents[j] >= 0 && parents[j] < j,
                "ForwardKinematicsTorch: parents[", j, "] is ", parents[j],
                ", expected 0..", j - 1);
  }
  at::Tensor rest;
  if (rest_pose.dim() == 2) {
    TORCH_CHECK(rest_pose.size(0) == num_joints && rest_pose.size(1) == 3,
                "ForwardKinematicsTorch: rest_pose must be (J, 3), got ",
                rest_pose.sizes());
    rest = rest_pose.unsqueeze(0).expand({n, num_joints, 3});
  } else {
    TORCH_CHECK(rest_pose.dim() == 3 && rest_pose.size(0) == n &&
                    rest_pose.size(1) == num_joints && rest_pose.size(2) == 3,
                "ForwardKinematicsTorch: rest_pose must be (N, J, 3), got ",
                rest_pose.sizes());
    rest = rest_pose;
  }
  std::vector<at::Tensor> global(num_joints);     // (N, 3, 3)
  std::vector<at::Tensor> positions(num_joints);  // (N, 3)
  global[0] = rotmats.select(1, 0);
  positions[0] = rest.select(1, 0);
  for (int64_t j = 1; j < num_joints; ++j) {
    const int p = parents[j];
    const at::Tensor offset = rest.select(1, j) - rest.select(1, p);
    global[j] = at::matmul(global[p], rotmats.select(1, j));
    positions[j] =
        positions[p] + at::matmul(global[p], offset.unsqueeze(-1)).squeeze(-1);
  }
  return at::stack(positions, 1);
}

}  // namespace mugl
