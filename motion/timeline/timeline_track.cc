#include "motion/timeline/timeline_track.h"

#include <algorithm>
#include <cstddef>
#include <vector>

#include "motion/rotation.h"
#include "motion/timeline/timeline_blend.h"
#include "motion/timeline/timeline_geometry.h"

namespace mugl {

void TrackJoints(const Skeleton& skeleton, const PersonTrack& track, int frame,
                 float* joints) {
  const int J = skeleton.num_joints();
  float local[kMaxJoints * 9] = {};
  const float* q = &track.rotations[static_cast<size_t>(frame) * J * 4];
  for (int j = 0; j < J; ++j) QuaternionToRotmat(q + 4 * j, local + 9 * j);
  ForwardKinematics(skeleton, local, joints, nullptr);
  const float* t = &track.translations[static_cast<size_t>(frame) * 3];
  for (int j = 0; j < J; ++j) {
    for (int k = 0; k < 3; ++k) joints[3 * j + k] += t[k];
  }
}

TrackEnd ComputeTrackEnd(const Skeleton& skeleton, const PersonTrack& track) {
  TrackEnd end;
  if (track.num_frames == 0) return end;
  const int J = skeleton.num_joints();
  end.present = true;
  end.has_velocity = track.num_frames >= 2;
  end.joints_last.resize(static_cast<size_t>(J) * 3);
  end.joints_prev.resize(static_cast<size_t>(J) * 3);
  TrackJoints(skeleton, track, track.num_frames - 1, end.joints_last.data());
  if (end.has_velocity) {
    TrackJoints(skeleton, track, track.num_frames - 2, end.joints_prev.data());
  } else {
    end.joints_prev = end.joints_last;
  }
  const float h1 = HeadingOfJoints(end.joints_last.data());
  const float h0 = HeadingOfJoints(end.joints_prev.data());
  end.heading_next = WrapAngle(h1 + WrapAngle(h1 - h0));
  for (int k = 0; k < 3; ++k) {
    end.root_next[k] = 2.0f * end.joints_last[k] - end.joints_prev[k];
  }
  return end;
}

void AppendPlacedPiece(const Skeleton& skeleton, const Motion& clip, int person,
                       int frames, const Placement& placement,
                       const BlendWindows& windows, PersonTrack* track) {
  const int J = skeleton.num_joints();
  const int P = clip.num_people;
  const size_t body_q = static_cast<size_t>(J) * 4;
  frames = std::min(frames, clip.num_frames);
  std::vector<float> rot(static_cast<size_t>(frames) * body_q);
  std::vector<float> trans(static_cast<size_t>(frames) * 3);
  const float* rest_root = skeleton.rest_pose.data();
  for (int f = 0; f < frames; ++f) {
    const size_t slot = static_cast<size_t>(f) * P + person;
    const float* q = &clip.rotations[slot * body_q];
    float* out = &rot[f * body_q];
    std::copy(q, q + body_q, out);
    PlaceRootRotation(placement, q, out);
    PlaceTranslation(placement, rest_root, &clip.trajectory[slot * 3],
                     &trans[f * 3]);
  }
  if (track->num_frames > 0) {
    const int n = track->num_frames;
    const bool prev_velocity = n >= 2;
    const bool next_velocity = frames >= 2;
    const float* pr1 = &track->rotations[static_cast<size_t>(n - 1) * body_q];
    const float* pr0 =
        prev_velocity ? &track->rotations[static_cast<size_t>(n - 2) * body_q]
                      : pr1;
    const float* pt1 = &track->translations[static_cast<size_t>(n - 1) * 3];
    const float* pt0 =
        prev_velocity ? &track->translations[static_cast<size_t>(n - 2) * 3]
                      : pt1;
    const float* nr1 = next_velocity ? &rot[body_q] : &rot[0];
    const float* nt1 = next_velocity ? &trans[3] : &trans[0];
    const SeamOffset offset = ComputeSeamOffset(
        J, pr0, pr1, pt0, pt1, &rot[0], nr1, &trans[0], nt1, prev_velocity,
        next_velocity, windows.rotation, windows.translation);
    for (int f = 0; f < frames && SeamOffsetActive(offset, f); ++f) {
      ApplySeamOffset(offset, f, &rot[f * body_q], &trans[f * 3]);
    }
  }
  track->rotations.insert(track->rotations.end(), rot.begin(), rot.end());
  track->translations.insert(track->translations.end(), trans.begin(),
                             trans.end());
  track->num_frames += frames;
}

}  // namespace mugl
