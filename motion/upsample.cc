#include "motion/upsample.h"

#include <algorithm>
#include <cstddef>
#include <limits>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "motion/rotation.h"

namespace mugl {
namespace {

// Bounds the output size a caller can ask for.
constexpr int kMaxUpsampleFactor = 64;

// Uniform Catmull-Rom between p1 (t = 0) and p2 (t = 1), for 3-vectors.
inline void CatmullRom3(const float* p0, const float* p1, const float* p2,
                        const float* p3, float t, float* out) {
  const float t2 = t * t, t3 = t2 * t;
  for (int k = 0; k < 3; ++k) {
    out[k] = 0.5f * (2.0f * p1[k] + (p2[k] - p0[k]) * t +
                     (2.0f * p0[k] - 5.0f * p1[k] + 4.0f * p2[k] - p3[k]) * t2 +
                     (3.0f * (p1[k] - p2[k]) + p3[k] - p0[k]) * t3);
  }
}

}  // namespace

absl::Status UpsampleMotion(const Skeleton& skeleton, int factor, Motion* m) {
  if (factor < 1 || factor > kMaxUpsampleFactor) {
    return absl::InvalidArgumentError(absl::StrCat("UpsampleMotion: factor ",
                                                   factor, ", expected 1..",
                                                   kMaxUpsampleFactor));
  }
  if (m->frame != CoordinateFrame::kCamera) {
    return absl::FailedPreconditionError(
        "UpsampleMotion: the motion must be in the camera frame");
  }
  if (m->num_frames < 0 || m->num_people < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("UpsampleMotion: ", m->num_frames, " frames, ",
                     m->num_people, " people"));
  }
  const size_t num_native = static_cast<size_t>(m->num_frames);
  if (num_native > 1 &&
      (num_native - 1) >
          static_cast<size_t>(std::numeric_limits<int>::max() - 1) /
              static_cast<size_t>(factor)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "UpsampleMotion: ", m->num_frames, " frames are too many to upsample"));
  }
  const size_t num_people = static_cast<size_t>(m->num_people);
  const size_t num_joints = static_cast<size_t>(skeleton.num_joints());
  const size_t bodies = num_native * num_people;
  if (m->rotations.size() != bodies * num_joints * 4) {
    return absl::InvalidArgumentError(
        absl::StrCat("UpsampleMotion: rotations has ", m->rotations.size(),
                     " values, expected ", bodies * num_joints * 4));
  }
  if (m->trajectory.size() != bodies * 3) {
    return absl::InvalidArgumentError(
        absl::StrCat("UpsampleMotion: trajectory has ", m->trajectory.size(),
                     " values, expected ", bodies * 3));
  }
  const bool have_joints = !m->joints.empty();
  if (have_joints && m->joints.size() != bodies * num_joints * 3) {
    return absl::InvalidArgumentError(absl::StrCat(
        "UpsampleMotion: joints has ", m->joints.size(), " values, expected ",
        bodies * num_joints * 3, " (or none)"));
  }

  m->fps *= static_cast<float>(factor);
  if (factor == 1 || num_native <= 1) {
    if (!have_joints) {
      // Fill them as promised, by FK.
      m->joints.resize(bodies * num_joints * 3);
      float local[kMaxJoints * 9];
      for (size_t b = 0; b < bodies; ++b) {
        for (size_t j = 0; j < num_joints; ++j) {
          QuaternionToRotmat(&m->rotations[(b * num_joints + j) * 4],
                             local + 9 * j);
        }
        float* out = &m->joints[b * num_joints * 3];
        ForwardKinematics(skeleton, local, out, nullptr);
        for (size_t j = 0; j < num_joints; ++j) {
          for (int k = 0; k < 3; ++k)
            out[3 * j + k] += m->trajectory[3 * b + k];
        }
      }
    }
    return absl::OkStatus();
  }

  // Sign-continuous native rotations.
  std::vector<float> native_rot = m->rotations;
  const size_t frame_q = num_people * num_joints * 4;  // floats per frame
  for (size_t l = 1; l < num_native; ++l) {
    for (size_t i = 0; i < frame_q; i += 4) {
      const float* prev = &native_rot[(l - 1) * frame_q + i];
      float* cur = &native_rot[l * frame_q + i];
      const float dot = prev[0] * cur[0] + prev[1] * cur[1] + prev[2] * cur[2] +
                        prev[3] * cur[3];
      if (dot < 0.0f) {
        for (int k = 0; k < 4; ++k) cur[k] = -cur[k];
      }
    }
  }

  const size_t num_out = (num_native - 1) * static_cast<size_t>(factor) + 1;
  std::vector<float> rotations(num_out * frame_q);
  std::vector<float> trajectory(num_out * num_people * 3);
  std::vector<float> joints(num_out * num_people * num_joints * 3);
  const float* native_traj = m->trajectory.data();
  float local[kMaxJoints * 9];

  for (size_t f = 0; f < num_out; ++f) {
    const size_t k = f / static_cast<size_t>(factor);
    const size_t s = f % static_cast<size_t>(factor);
    const float t = static_cast<float>(s) / static_cast<float>(factor);
    const size_t k0 = k == 0 ? 0 : k - 1;
    const size_t k2 = std::min(k + 1, num_native - 1);
    const size_t k3 = std::min(k + 2, num_native - 1);
    for (size_t p = 0; p < num_people; ++p) {
      float* q_out = &rotations[(f * num_people + p) * num_joints * 4];
      float* traj_out = &trajectory[(f * num_people + p) * 3];
      float* joints_out = &joints[(f * num_people + p) * num_joints * 3];
      const float* q_a = &native_rot[(k * num_people + p) * num_joints * 4];
      const float* traj_k = native_traj + (k * num_people + p) * 3;
      if (s == 0) {  // a native frame: copy
        std::copy(q_a, q_a + num_joints * 4, q_out);
        std::copy(traj_k, traj_k + 3, traj_out);
        if (have_joints) {
          const float* src = &m->joints[(k * num_people + p) * num_joints * 3];
          std::copy(src, src + num_joints * 3, joints_out);
          continue;
        }
      } else {
        const float* q_b = &native_rot[(k2 * num_people + p) * num_joints * 4];
        for (size_t j = 0; j < num_joints; ++j) {
          Slerp(q_a + 4 * j, q_b + 4 * j, t, q_out + 4 * j);
        }
        CatmullRom3(native_traj + (k0 * num_people + p) * 3, traj_k,
                    native_traj + (k2 * num_people + p) * 3,
                    native_traj + (k3 * num_people + p) * 3, t, traj_out);
      }
      for (size_t j = 0; j < num_joints; ++j) {
        QuaternionToRotmat(q_out + 4 * j, local + 9 * j);
      }
      ForwardKinematics(skeleton, local, joints_out, nullptr);
      for (size_t j = 0; j < num_joints; ++j) {
        for (int c = 0; c < 3; ++c) joints_out[3 * j + c] += traj_out[c];
      }
    }
  }

  m->num_frames = static_cast<int>(num_out);
  m->rotations = std::move(rotations);
  m->trajectory = std::move(trajectory);
  m->joints = std::move(joints);
  return absl::OkStatus();
}

}  // namespace mugl
