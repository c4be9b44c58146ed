#include "motion/frame.h"

#include <cstddef>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace mugl {
namespace {

// InvalidArgument unless `size` is 0 or `expected`.
absl::Status CheckEmptyOrSize(const char* name, size_t size, size_t expected) {
  if (size == 0 || size == expected) return absl::OkStatus();
  return absl::InvalidArgumentError(
      absl::StrCat("ConvertMotionFrame: ", name, " has ", size,
                   " values, expected ", expected, " (or none)"));
}

}  // namespace

void FlipPositionsYUp(float* xyz, size_t count_points) {
  for (size_t i = 0; i < count_points; ++i) {
    xyz[3 * i + 1] = -xyz[3 * i + 1];
    xyz[3 * i + 2] = -xyz[3 * i + 2];
  }
}

void CameraToYUpPositions(float* xyz, size_t count_points,
                          const float centre[3]) {
  const float cx = centre[0], cy = centre[1], cz = centre[2];
  for (size_t i = 0; i < count_points; ++i) {
    float* p = xyz + 3 * i;
    p[0] = p[0] - cx;
    p[1] = -p[1] - cy;
    p[2] = -p[2] - cz;
  }
}

void YUpToCameraPositions(float* xyz, size_t count_points,
                          const float centre[3]) {
  const float cx = centre[0], cy = centre[1], cz = centre[2];
  for (size_t i = 0; i < count_points; ++i) {
    float* p = xyz + 3 * i;
    p[0] = p[0] + cx;
    p[1] = -(p[1] + cy);
    p[2] = -(p[2] + cz);
  }
}

void ConjugateRotmatsYUp(float* r9, size_t count) {
  // (F R F)_ik = f_i f_k r_ik with f = (1, -1, -1): the sign flips where
  // exactly one of i, k is 0.
  for (size_t i = 0; i < count; ++i) {
    float* r = r9 + 9 * i;
    r[1] = -r[1];
    r[2] = -r[2];
    r[3] = -r[3];
    r[6] = -r[6];
  }
}

void ConjugateQuaternionsYUp(float* wxyz, size_t count) {
  // q_F = (0, 1, 0, 0); q_F q q_F^* keeps w and rotates the vector part by F.
  for (size_t i = 0; i < count; ++i) {
    wxyz[4 * i + 2] = -wxyz[4 * i + 2];
    wxyz[4 * i + 3] = -wxyz[4 * i + 3];
  }
}

Skeleton FlipSkeletonYUp(const Skeleton& camera_skeleton) {
  Skeleton flipped = camera_skeleton;
  const size_t num_joints = static_cast<size_t>(flipped.num_joints());
  FlipPositionsYUp(flipped.rest_pose.data(), num_joints);
  FlipPositionsYUp(flipped.offsets.data(), num_joints);
  return flipped;
}

absl::Status ConvertMotionFrame(Motion* m, const Skeleton& camera_skeleton) {
  if (m->frame == CoordinateFrame::kYUpCentered) return absl::OkStatus();
  if (m->num_frames < 0 || m->num_people < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("ConvertMotionFrame: ", m->num_frames, " frames, ",
                     m->num_people, " people"));
  }
  const size_t num_joints = static_cast<size_t>(camera_skeleton.num_joints());
  const size_t bodies =
      static_cast<size_t>(m->num_frames) * static_cast<size_t>(m->num_people);
  if (absl::Status s =
          CheckEmptyOrSize("joints", m->joints.size(), bodies * num_joints * 3);
      !s.ok()) {
    return s;
  }
  if (absl::Status s =
          CheckEmptyOrSize("trajectory", m->trajectory.size(), bodies * 3);
      !s.ok()) {
    return s;
  }
  if (absl::Status s = CheckEmptyOrSize("rotations", m->rotations.size(),
                                        bodies * num_joints * 4);
      !s.ok()) {
    return s;
  }

  // Person 1's root joint in frame 0, camera frame.
  float root[3] = {0.0f, 0.0f, 0.0f};
  if (!m->joints.empty()) {
    for (int k = 0; k < 3; ++k) root[k] = m->joints[k];
  } else if (!m->trajectory.empty()) {
    for (int k = 0; k < 3; ++k) {
      root[k] = camera_skeleton.rest_pose[k] + m->trajectory[k];
    }
  }
  const float centre[3] = {root[0], -root[1], -root[2]};

  CameraToYUpPositions(m->joints.data(), m->joints.size() / 3, centre);
  CameraToYUpPositions(m->trajectory.data(), m->trajectory.size() / 3, centre);
  ConjugateQuaternionsYUp(m->rotations.data(), m->rotations.size() / 4);
  m->frame = CoordinateFrame::kYUpCentered;
  return absl::OkStatus();
}

}  // namespace mugl
