// A synthetic SMPL-X body model for tests (the official files may not be
// shipped): random but well-formed arrays with the official keys, shapes and
// SMPL-X's real 55-joint tree, a humanoid-ish rest mesh around a skeleton,
// sparse skinning weights (some on the hand and eye joints), normalised
// J_regressor rows, plus an object-array member (joint2num) of junk pickle
// bytes that readers must skip. Test-only; pure functions (deterministic in
// the seed), thread-safe.
#ifndef MUGL_TESTS_MOTION_BODY_SYNTHETIC_BODY_MODEL_H_
#define MUGL_TESTS_MOTION_BODY_SYNTHETIC_BODY_MODEL_H_

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace mugl::testing {

// SMPL-X's 55 parents (kintree_table row 0; the smplx package's
// `parents`): the first 24 are kMuglParents (motion/kinematics.h); then
// right_eye (24) under head (15), the left hand's index, middle, pinky, ring
// and thumb chains of three (25..39) from left_wrist (20), and the right
// hand's (40..54) from right_wrist (21). Source: the SMPL-X kinematic tree as
// the smplx package (github.com/vchoutas/smplx, joint_names.py order) loads
// it from SMPLX_NEUTRAL.npz.
inline constexpr int kSmplxParents[55] = {
    -1, 0,  0,  0,  1,  2,  3,  4,  5,  6,  7,  8,  9,  9,  9,  12, 13, 14, 16,
    17, 18, 19, 15, 15, 15, 20, 25, 26, 20, 28, 29, 20, 31, 32, 20, 34, 35, 20,
    37, 38, 21, 40, 41, 21, 43, 44, 21, 46, 47, 21, 49, 50, 21, 52, 53};

struct SyntheticModelOptions {
  int num_vertices = 300;
  int num_faces = 500;
  int num_shape_dirs = 20;
  bool deflate = false;              // numpy.savez_compressed instead of savez
  bool float32 = false;              // float arrays as '<f4'
  bool posedirs_transposed = false;  // (486, V * 3) instead of (V, 3, 486)
  bool root_parent_minus_one = false;  // int64 -1 instead of uint32 2^32 - 1
  // The rest mesh's scale (metres from a joint to its vertices).
  double vertex_spread = 0.04;
};

// The model's members as (name, .npy bytes), in a fixed order, so a test can
// replace or drop one before building the archive.
std::vector<std::pair<std::string, std::string>> SyntheticSmplxArrays(
    uint32_t seed, const SyntheticModelOptions& options = {});

// An .npz of `arrays`: stored (as numpy.savez and SerializeNpz write it) or
// deflated (raw deflate, as numpy.savez_compressed writes).
std::string SyntheticNpz(
    const std::vector<std::pair<std::string, std::string>>& arrays,
    bool deflate);

// SyntheticNpz(SyntheticSmplxArrays(seed, options), options.deflate).
std::string SyntheticSmplxModelNpz(uint32_t seed,
                                   const SyntheticModelOptions& options = {});

// The skeleton (24 x 3, metres, y up) the synthetic rest mesh is built
// around; J(betas = 0) is near it, not equal.
std::vector<double> SyntheticRestJoints(uint32_t seed);

}  // namespace mugl::testing

#endif  // MUGL_TESTS_MOTION_BODY_SYNTHETIC_BODY_MODEL_H_
