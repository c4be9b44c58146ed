// The generator's 6-D to rotation-matrix and matrix to quaternion
// conversions, eight joints at a time with AVX2 when the CPU has it (chosen
// at run time), giving the same bytes as motion/rotation.h's
// Rot6dToRotmatBatch and RotmatToQuaternion: the same operations in the same
// order (no fused multiply-adds; IEEE division and square root are exact in
// either form; a branch becomes a choice between lanes computed both ways).
// Elsewhere it calls the scalar functions.
//
// Who may call it: the generator (and its tests). Pure function on caller
// buffers; thread-safe.
#ifndef MUGL_MODEL_FAST_ROTATION_H_
#define MUGL_MODEL_FAST_ROTATION_H_

#include <cstddef>

namespace mugl {

// r9 (count x 9, row-major matrices) from x6 (count x 6), as
// Rot6dToRotmatBatch(x6, count, r9).
void FastRot6dToRotmatBatch(const float* x6, size_t count, float* r9);

// wxyz (count x 4) from r9 (count x 9), as RotmatToQuaternion on each, eight
// at a time with AVX2 (the same bytes).
void FastRotmatToQuaternionBatch(const float* r9, size_t count, float* wxyz);

}  // namespace mugl

#endif  // MUGL_MODEL_FAST_ROTATION_H_
