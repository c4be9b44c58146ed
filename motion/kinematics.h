// Forward kinematics of the MUGL skeleton (the first 24 joints of the SMPL-X
// tree): a rest pose, its parents and offsets, and the chain of per-joint
// rotations that turns local rotations into joint positions.
//
// Convention (ARCHITECTURE.md, "Rotations and kinematics"): offsets are
// o_0 = J_0 and o_j = J_j - J_parent(j); joint j's transform is its parent's
// transform times [R_j | o_j], starting from [R_0 | o_0], and its position is
// the translation of that transform, so the root sits at J_0 (not at the
// origin) whatever R_0 is.
//
// The raw functions work on caller-owned float arrays, use only stack scratch
// (hence the joint limit) and never touch LibTorch: the fast path's per-frame
// kernels, callable from any code. ForwardKinematicsTorch is the batched,
// differentiable reference/training version; it throws c10::Error on bad
// input (wrap it in RunTorchGuarded where a Status is wanted).
//
// Everything here is pure and thread-safe; a Skeleton is an immutable value
// once made and may be shared between threads.
#ifndef MUGL_MOTION_KINEMATICS_H_
#define MUGL_MOTION_KINEMATICS_H_

#include <vector>

#include "absl/status/statusor.h"

namespace mugl {

// The most joints a Skeleton may have (the raw kernels keep J matrices on the
// stack).
inline constexpr int kMaxJoints = 64;

// The MUGL skeleton's parents (24 joints).
inline constexpr int kMuglNumJoints = 24;
inline constexpr int kMuglParents[kMuglNumJoints] = {
    -1, 0, 0, 0,  1,  2,  3,  4,  5,  6,  7,  8,
    9,  9, 9, 12, 13, 14, 16, 17, 18, 19, 15, 15};

// The MUGL skeleton's joint names, in the order of every joint array (the
// SMPL-X body order); the manifest does not carry names. What the server
// tells clients (ModelInfo.joint_names) and the exporters write.
inline constexpr const char* kMuglJointNames[kMuglNumJoints] = {
    "pelvis",        "left_hip",       "right_hip",    "spine1",
    "left_knee",     "right_knee",     "spine2",       "left_ankle",
    "right_ankle",   "spine3",         "left_foot",    "right_foot",
    "neck",          "left_collar",    "right_collar", "head",
    "left_shoulder", "right_shoulder", "left_elbow",   "right_elbow",
    "left_wrist",    "right_wrist",    "jaw",          "left_eye"};

// A kinematic tree with its rest pose. Make one with MakeSkeleton, which
// checks the invariants every function here relies on.
struct Skeleton {
  std::vector<float> rest_pose;  // J * 3: rest joint positions J_j
  std::vector<int> parents;      // J: parents[0] == -1, 0 <= parents[j] < j
  std::vector<float> offsets;    // J * 3: o_0 = J_0, o_j = J_j - J_parent(j)

  int num_joints() const { return static_cast<int>(parents.size()); }
};

// Builds a Skeleton and its offsets. InvalidArgument unless
// 1 <= J <= kMaxJoints, rest_pose has J * 3 finite values, parents[0] == -1
// and 0 <= parents[j] < j for j >= 1 (parents come before their children).
absl::StatusOr<Skeleton> MakeSkeleton(std::vector<float> rest_pose,
                                      std::vector<int> parents);

// One frame of forward kinematics. `local_rotmats` holds J row-major 3x3
// rotations, each relative to its parent (the root's to the frame);
// `joints_out` receives J * 3 positions; `global_rotmats_out` (J * 9, or
// nullptr) the accumulated rotations. Outputs may not overlap the input.
void ForwardKinematics(const Skeleton& skeleton, const float* local_rotmats,
                       float* joints_out, float* global_rotmats_out);

// ForwardKinematics on J 6-D rotations (J * 6 floats, joint-major, as the
// network emits them), converting with Rot6dToRotmat on the way.
void ForwardKinematicsRot6d(const Skeleton& skeleton, const float* rot6d,
                            float* joints_out);

}  // namespace mugl

#endif  // MUGL_MOTION_KINEMATICS_H_
