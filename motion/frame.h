// Conversion of motions between the model's camera frame and the y-up,
// person-centred frame (CoordinateFrame in motion/motion.h).
//
// kCamera -> kYUpCentered: every point p becomes F p - c, with F = diag(1, -1,
// -1) (180 degrees about x) and c = F times person 1's root joint in frame 0;
// trajectories transform like points; every local rotation R becomes
// F R F^T (quaternion (w, x, y, z) -> (w, x, -y, -z)), and the skeleton's rest
// pose and offsets become F J and F o (FlipSkeletonYUp). Forward kinematics of
// the converted rotations on the flipped skeleton, plus the converted
// trajectory, then gives the converted joints.
//
// Plain loops on caller-owned arrays, no LibTorch, no allocation: callable from
// any code (generator, exporters, server). Pure functions; thread-safe as long
// as no two threads write the same arrays.
#ifndef MUGL_MOTION_FRAME_H_
#define MUGL_MOTION_FRAME_H_

#include <cstddef>

#include "absl/status/status.h"
#include "motion/kinematics.h"
#include "motion/motion.h"

namespace mugl {

// Applies F = diag(1, -1, -1) to `count_points` consecutive xyz points in
// place. F is its own inverse, so this also converts back.
void FlipPositionsYUp(float* xyz, size_t count_points);

// p -> F p - centre for `count_points` consecutive xyz points in place.
// `centre` is in the flipped frame (F times the camera-frame origin point).
void CameraToYUpPositions(float* xyz, size_t count_points,
                          const float centre[3]);

// The inverse: p -> F (p + centre).
void YUpToCameraPositions(float* xyz, size_t count_points,
                          const float centre[3]);

// R -> F R F^T for `count` consecutive row-major 3x3 matrices in place (negates
// the entries r01, r02, r10, r20). Its own inverse.
void ConjugateRotmatsYUp(float* r9, size_t count);

// The same on `count` consecutive quaternions (w, x, y, z): (w, x, -y, -z).
// Its own inverse.
void ConjugateQuaternionsYUp(float* wxyz, size_t count);

// The skeleton in the y-up frame: rest pose and offsets multiplied by F (the
// parents are unchanged). Not centred: a y-up joint is FK on this skeleton plus
// the y-up trajectory, which carries the centring.
Skeleton FlipSkeletonYUp(const Skeleton& camera_skeleton);

// Converts `m` in place from kCamera to kYUpCentered and sets m->frame: joints
// and trajectory as points, rotations (if present) conjugated. The centre is
// person 1's root joint in frame 0, from m->joints, or (if m->joints is empty)
// camera_skeleton's J_0 plus the frame-0 trajectory. A motion already in
// kYUpCentered is left as it is. InvalidArgument if the array sizes do not
// match num_frames, num_people and the skeleton's joint count; `m` is then
// unchanged.
absl::Status ConvertMotionFrame(Motion* m, const Skeleton& camera_skeleton);

}  // namespace mugl

#endif  // MUGL_MOTION_FRAME_H_
