#include "motion/timeline/timeline_match.h"

#include <cmath>
#include <cstddef>

#include "motion/timeline/timeline_geometry.h"

namespace mugl {
namespace {

const float* ClipJoints(const Motion& clip, int frame, int person,
                        int num_joints) {
  const size_t slot = static_cast<size_t>(frame) * clip.num_people + person;
  return &clip.joints[slot * num_joints * 3];
}

}  // namespace

Placement PlacementOnto(const Motion& clip, int person, const TrackEnd& end) {
  const int J = static_cast<int>(
      clip.joints.size() /
      (static_cast<size_t>(clip.num_frames) * clip.num_people * 3));
  const float* j0 = ClipJoints(clip, 0, person, J);
  Placement p;
  p.yaw = WrapAngle(HeadingOfJoints(j0) - end.heading_next);
  for (int k = 0; k < 3; ++k) p.pivot[k] = j0[k];
  p.shift[0] = end.root_next[0] - j0[0];
  p.shift[1] = 0;
  p.shift[2] = end.root_next[2] - j0[2];
  return p;
}

Placement PartnerPlacement(const Motion& clip, const Placement& first,
                           const TrackEnd& partner_end, float max_offset,
                           float max_turn) {
  const int J = static_cast<int>(
      clip.joints.size() /
      (static_cast<size_t>(clip.num_frames) * clip.num_people * 3));
  const float* j0 = ClipJoints(clip, 0, 1, J);
  // Heading and root of person 2 under person 1's placement.
  float left[3], right[3], root[3];
  PlacePoint(first, j0 + 3, left);
  PlacePoint(first, j0 + 6, right);
  PlacePoint(first, j0, root);
  const float hips[9] = {0,       0,        0,        left[0], left[1],
                         left[2], right[0], right[1], right[2]};
  float turn = WrapAngle(HeadingOfJoints(hips) - partner_end.heading_next);
  float extra_turn = 0;
  if (turn > max_turn) extra_turn = turn - max_turn;
  if (turn < -max_turn) extra_turn = turn + max_turn;
  const float dx = partner_end.root_next[0] - root[0];
  const float dz = partner_end.root_next[2] - root[2];
  const float distance = std::sqrt(dx * dx + dz * dz);
  float extra[2] = {0, 0};
  if (distance > max_offset) {
    const float k = 1.0f - max_offset / distance;
    extra[0] = k * dx;
    extra[1] = k * dz;
  }
  // The rigid motion with the total turn that takes the clip's root to
  // where person 1's placement put it, plus the extra shift.
  Placement p;
  p.yaw = first.yaw + extra_turn;
  for (int k = 0; k < 3; ++k) p.pivot[k] = j0[k];
  p.shift[0] = root[0] + extra[0] - j0[0];
  p.shift[1] = root[1] - j0[1];
  p.shift[2] = root[2] + extra[1] - j0[2];
  return p;
}

float ContinuationCost(const Motion& clip, int person,
                       const Placement& placement, const TrackEnd& end,
                       int num_joints) {
  const float* c0 = ClipJoints(clip, 0, person, num_joints);
  const float* c1 =
      ClipJoints(clip, clip.num_frames >= 2 ? 1 : 0, person, num_joints);
  const float* e1 = end.joints_last.data();
  const float* e0 = end.joints_prev.data();
  float pose = 0, velocity = 0;
  for (int j = 0; j < num_joints; ++j) {
    float p0[3], p1[3];
    PlacePoint(placement, c0 + 3 * j, p0);
    PlacePoint(placement, c1 + 3 * j, p1);
    for (int k = 0; k < 3; ++k) {
      const float last_step = e1[3 * j + k] - e0[3 * j + k];
      const float extrapolated = e1[3 * j + k] + last_step;
      const float dp = p0[k] - extrapolated;
      const float dv = (p1[k] - p0[k]) - last_step;
      pose += dp * dp;
      velocity += dv * dv;
    }
  }
  return (pose + kMatchVelocityWeight * velocity) /
         static_cast<float>(num_joints);
}

}  // namespace mugl
