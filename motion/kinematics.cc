#include "motion/kinematics.h"

#include <cmath>
#include <cstddef>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "motion/rotation.h"

namespace mugl {
namespace {

// p_j = p_parent + G_parent o_j and G_j = G_parent R_j, for one joint j >= 1.
inline void ChainJoint(const float* g_parent, const float* p_parent,
                       const float* offset, const float* local, float* g,
                       float* p) {
  MatMul3(g_parent, local, g);
  float d[3];
  MatVec3(g_parent, offset, d);
  p[0] = d[0] + p_parent[0];
  p[1] = d[1] + p_parent[1];
  p[2] = d[2] + p_parent[2];
}

}  // namespace

absl::StatusOr<Skeleton> MakeSkeleton(std::vector<float> rest_pose,
                                      std::vector<int> parents) {
  const size_t num_joints = parents.size();
  if (num_joints < 1 || num_joints > static_cast<size_t>(kMaxJoints)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "MakeSkeleton: ", num_joints, " joints, expected 1..", kMaxJoints));
  }
  if (rest_pose.size() != 3 * num_joints) {
    return absl::InvalidArgumentError(
        absl::StrCat("MakeSkeleton: rest pose has ", rest_pose.size(),
                     " values, expected 3 * ", num_joints));
  }
  for (size_t i = 0; i < rest_pose.size(); ++i) {
    if (!std::isfinite(rest_pose[i])) {
      return absl::InvalidArgumentError(
          absl::StrCat("MakeSkeleton: rest pose value ", i, " is not finite"));
    }
  }
  if (parents[0] != -1) {
    return absl::InvalidArgumentError(absl::StrCat(
        "MakeSkeleton: parents[0] is ", parents[0], ", expected -1"));
  }
  for (size_t j = 1; j < num_joints; ++j) {
    if (parents[j] < 0 || static_cast<size_t>(parents[j]) >= j) {
      return absl::InvalidArgumentError(absl::StrCat("MakeSkeleton: parents[",
                                                     j, "] is ", parents[j],
                                                     ", expected 0..", j - 1));
    }
  }
  Skeleton skeleton;
  skeleton.offsets.resize(3 * num_joints);
  for (int k = 0; k < 3; ++k) skeleton.offsets[k] = rest_pose[k];
  for (size_t j = 1; j < num_joints; ++j) {
    const size_t p = static_cast<size_t>(parents[j]);
    for (int k = 0; k < 3; ++k) {
      skeleton.offsets[3 * j + k] = rest_pose[3 * j + k] - rest_pose[3 * p + k];
    }
  }
  skeleton.rest_pose = std::move(rest_pose);
  skeleton.parents = std::move(parents);
  return skeleton;
}

void ForwardKinematics(const Skeleton& skeleton, const float* local_rotmats,
                       float* joints_out, float* global_rotmats_out) {
  float scratch[kMaxJoints * 9];
  float* g = global_rotmats_out != nullptr ? global_rotmats_out : scratch;
  const int num_joints = skeleton.num_joints();
  const float* offsets = skeleton.offsets.data();
  const int* parents = skeleton.parents.data();
  for (int i = 0; i < 9; ++i) g[i] = local_rotmats[i];
  for (int k = 0; k < 3; ++k) joints_out[k] = offsets[k];
  for (int j = 1; j < num_joints; ++j) {
    const int p = parents[j];
    ChainJoint(g + 9 * p, joints_out + 3 * p, offsets + 3 * j,
               local_rotmats + 9 * j, g + 9 * j, joints_out + 3 * j);
  }
}

void ForwardKinematicsRot6d(const Skeleton& skeleton, const float* rot6d,
                            float* joints_out) {
  float g[kMaxJoints * 9];
  float local[9];
  const int num_joints = skeleton.num_joints();
  const float* offsets = skeleton.offsets.data();
  const int* parents = skeleton.parents.data();
  Rot6dToRotmat(rot6d, g);
  for (int k = 0; k < 3; ++k) joints_out[k] = offsets[k];
  for (int j = 1; j < num_joints; ++j) {
    const int p = parents[j];
    Rot6dToRotmat(rot6d + 6 * j, local);
    ChainJoint(g + 9 * p, joints_out + 3 * p, offsets + 3 * j, local, g + 9 * j,
               joints_out + 3 * j);
  }
}

}  // namespace mugl
