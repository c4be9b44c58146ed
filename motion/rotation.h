// Rotation kernels: the network's 6-D rotation representation, rotation
// matrices, unit quaternions and slerp.
//
// The raw functions work on caller-owned float arrays (3x3 matrices row-major,
// quaternions as w, x, y, z), never allocate and never use LibTorch: they are
// the fast path's per-frame kernels and may be called from any code. The
// *Torch function is the reference ("plain") and training version: batched and
// differentiable; it signals bad input by throwing c10::Error, so callers that
// return a Status wrap it in RunTorchGuarded (model/torch_guard.h).
//
// All functions are pure (no state) and thread-safe. Unless stated otherwise an
// output may not overlap an input.
#ifndef MUGL_MOTION_ROTATION_H_
#define MUGL_MOTION_ROTATION_H_

#include <cstddef>

namespace mugl {

// The eps of the normalisations in the 6-D to matrix map: a vector v becomes
// v / max(|v|, kRot6dEps), as PyTorch's F.normalize(v, eps=1e-6) computes it.
inline constexpr float kRot6dEps = 1e-6f;

// 6-D rotation to a 3x3 rotation matrix. `x6` read as a 3x2 matrix in row
// order has columns a1 = (x0, x2, x4) and a2 = (x1, x3, x5);
// b1 = a1 / max(|a1|, eps), b2 = normalise(a2 - (b1 . a2) b1) (same eps),
// b3 = b1 x b2, and `r9` (row-major) has columns b1, b2, b3. Degenerate input
// (e.g. all zeros) gives a finite, non-orthonormal matrix.
void Rot6dToRotmat(const float* x6, float* r9);

// Rot6dToRotmat on `count` consecutive 6-vectors, writing `count` matrices.
void Rot6dToRotmatBatch(const float* x6, size_t count, float* r9);

// The inverse of Rot6dToRotmat on rotation matrices: the first two columns,
// x = (r00, r01, r10, r11, r20, r21). `x6` may alias `r9`.
void RotmatToRot6d(const float* r9, float* x6);

// Rotation matrix to a unit quaternion (w, x, y, z) with w >= 0, by Shepperd's
// method (the branch with the largest diagonal term, so it stays accurate near
// 180 degrees). The input is assumed to be (close to) orthonormal.
void RotmatToQuaternion(const float* r9, float* wxyz);

// Quaternion (w, x, y, z) to a rotation matrix. The quaternion need not be
// unit: it is normalised first; a zero quaternion gives the identity.
void QuaternionToRotmat(const float* wxyz, float* r9);

// Spherical linear interpolation from unit quaternion q0 (t = 0) to q1 (t = 1)
// along the shortest arc (q1 is negated if q0 . q1 < 0). Falls back to
// normalised linear interpolation when the two are nearly parallel. The result
// is normalised. `out` may alias q0 or q1.
void Slerp(const float* q0, const float* q1, float t, float* out);

// out = a * b for row-major 3x3 matrices. `out` may alias `a` or `b`.
void MatMul3(const float* a, const float* b, float* out);

// out = m * v for a row-major 3x3 matrix and a 3-vector. `out` may alias `v`.
void MatVec3(const float* m, const float* v, float* out);

}  // namespace mugl

#endif  // MUGL_MOTION_ROTATION_H_
