// Temporal upsampling of a generated motion (OutputOptions::upsample): a motion
// of L native frames becomes (L - 1) * factor + 1 frames at factor times the
// frame rate. Rotations are interpolated by quaternion slerp, the trajectory by
// a uniform Catmull-Rom spline, and the joints are recomputed by forward
// kinematics, so every bone keeps its rest length.
//
// Plain float loops, no LibTorch: callable from any code. Not synchronised:
// one thread per Motion.
#ifndef MUGL_MOTION_UPSAMPLE_H_
#define MUGL_MOTION_UPSAMPLE_H_

#include "absl/status/status.h"
#include "motion/kinematics.h"
#include "motion/motion.h"

namespace mugl {

// Upsamples `m` in place by `factor` (>= 1). `m` must be in
// CoordinateFrame::kCamera (so that `skeleton`, the camera-frame rest pose,
// applies) with num_frames L >= 0, num_people P >= 1 and
//   joints     L x P x J x 3 (or empty),
//   trajectory L x P x 3: the translation added to each person's FK output,
//   rotations  L x P x J x 4: local unit quaternions (w, x, y, z), required.
// Output frame f = k * factor + s (0 <= s < factor) lies between native frames
// k and k + 1 at t = s / factor:
//  - rotations: per person and joint, the native sequence is first made
//    sign-continuous (each quaternion negated if its dot product with the
//    previous one is negative), then slerped; native frames keep their values
//    (up to that sign);
//  - trajectory: uniform Catmull-Rom through the native points with the end
//    points duplicated; native frames are reproduced exactly;
//  - joints: ForwardKinematics of the interpolated rotations plus the
//    interpolated trajectory; at native frames the input joints are kept as
//    they are (if given; otherwise they are computed the same way).
// fps is multiplied by factor (also when L <= 1, where the frames stay as
// they are). InvalidArgument on bad sizes or factor; FailedPrecondition if
// `m` is not in kCamera. On error `m` is unchanged.
absl::Status UpsampleMotion(const Skeleton& skeleton, int factor, Motion* m);

}  // namespace mugl

#endif  // MUGL_MOTION_UPSAMPLE_H_
