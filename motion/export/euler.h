// Euler angles for the BVH export: unit quaternions to rotation matrices in
// double precision, and rotation matrices to the Z-X-Y angles of BVH's
// "Zrotation Xrotation Yrotation" channels (R = Rz(z) Rx(x) Ry(y), each a
// right-handed rotation about the parent's axis, angles in degrees).
// Pure functions on caller-owned arrays; thread-safe.
#ifndef MUGL_MOTION_EXPORT_EULER_H_
#define MUGL_MOTION_EXPORT_EULER_H_

namespace mugl {

// (w, x, y, z), normalised first (a zero quaternion gives the identity), to a
// row-major 3x3 rotation matrix, computed in double.
void QuaternionToRotmatF64(const float* wxyz, double* r9);

// Decomposes a rotation matrix as Rz(z) Rx(x) Ry(y) with x in [-90, 90]
// degrees and z, y in (-180, 180]. At gimbal lock (x = +-90) y is 0 and z
// carries the remaining rotation about the shared axis. `zxy_degrees`
// receives z, x, y in that order.
void RotmatToEulerZXY(const double* r9, double* zxy_degrees);

}  // namespace mugl

#endif  // MUGL_MOTION_EXPORT_EULER_H_
