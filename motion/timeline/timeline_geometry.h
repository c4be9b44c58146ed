// Small rigid-body helpers of the timeline composer: quaternion products,
// logarithm and exponential, rotations about the vertical axis (the camera
// frame's y, which points down), the rigid placement of a clip, and a
// person's heading.
//
// Callers: timeline_blend.cc, timeline_track.cc, timeline_match.cc,
// timeline_compose.cc (and their tests). Pure functions on caller-owned
// arrays; thread-safe. Quaternions are (w, x, y, z).
#ifndef MUGL_MOTION_TIMELINE_TIMELINE_GEOMETRY_H_
#define MUGL_MOTION_TIMELINE_TIMELINE_GEOMETRY_H_

namespace mugl {

// out = a * b (may alias either input).
void QuatMul(const float* a, const float* b, float* out);
// out = conjugate of q (the inverse of a unit quaternion).
void QuatConj(const float* q, float* out);
// The rotation vector (axis times angle, |v| <= pi) of unit quaternion q,
// taking the shorter of q and -q.
void QuatLog(const float* q, float* v3);
// The unit quaternion of rotation vector v.
void QuatExp(const float* v3, float* q);
// The rotation by `angle` radians about +y: (cos a/2, 0, sin a/2, 0).
void YawQuat(float angle, float* q);
// Wraps an angle into (-pi, pi].
float WrapAngle(float angle);

// A rigid motion about the vertical axis: p -> Ry(yaw) (p - pivot) + pivot +
// shift, with Ry(a) = [[cos a, 0, sin a], [0, 1, 0], [-sin a, 0, cos a]]. It
// turns a heading (below) h into h - yaw.
struct Placement {
  float yaw = 0;
  float pivot[3] = {0, 0, 0};
  float shift[3] = {0, 0, 0};
};
void PlacePoint(const Placement& placement, const float* p, float* out);
// A person's translation t (its root joint at rest_root + t).
void PlaceTranslation(const Placement& placement, const float* rest_root,
                      const float* t, float* out);
// A root rotation: YawQuat(yaw) * q.
void PlaceRootRotation(const Placement& placement, const float* q, float* out);

// The heading of a person from its global joints (J x 3, MUGL order): the
// angle atan2(z, x) of the left hip minus the right hip (joints 1 and 2) in
// the horizontal plane; 0 if that vector is vertical.
float HeadingOfJoints(const float* joints);

}  // namespace mugl

#endif  // MUGL_MOTION_TIMELINE_TIMELINE_GEOMETRY_H_
