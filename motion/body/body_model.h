// An SMPL-X body model read from the user's own SMPLX_<GENDER>.npz (the
// official file; its licence forbids shipping it, so the project never does):
// the arrays linear blend skinning and the shape fit need, checked. Read once
// at start by mugl-client / mugl-sample (--body-model) and mugl-dataset; the
// value is immutable afterwards and may be shared between threads.
//
// Official layout (dense arrays, float64 unless said): v_template (V, 3),
// shapedirs (V, 3, S) (S = 300 shape + 100 expression in v1.1, 10 + 10 in
// older files; the first columns are shape), posedirs (V, 3, 486) or
// (486, V * 3) as some releases store it, J_regressor (55, V), weights
// (V, 55), kintree_table (2, 55) integers (row 0 the parents, the root's
// parent 2^32 - 1 or -1), f (F, 3) integer faces. Other members (hand PCA,
// joint2num object arrays...) are ignored.
#ifndef MUGL_MOTION_BODY_BODY_MODEL_H_
#define MUGL_MOTION_BODY_BODY_MODEL_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace mugl {

inline constexpr int kSmplxNumJoints = 55;

struct SmplxBodyModel {
  std::string source;               // the path (or name) it was read from
  int num_vertices = 0;             // V
  int num_shape_dirs = 0;           // S (shape and expression columns)
  int num_pose_dirs = 0;            // 486 for SMPL-X (54 joints x 9)
  std::vector<double> v_template;   // V * 3
  std::vector<double> shapedirs;    // V * 3 * S, as stored (v, xyz, s)
  std::vector<double> posedirs;     // V * 3 * P, (v, xyz, p)
  std::vector<double> j_regressor;  // 55 * V
  std::vector<double> weights;      // V * 55
  std::vector<int> parents;         // 55: parents[0] == -1, parents[j] < j
  std::vector<int32_t> faces;       // F * 3, each in [0, V)
};

// Parses the .npz bytes of an SMPL-X model. InvalidArgument naming `source`
// and the key for: a missing key, a wrong rank or shape (also one
// inconsistent with V or 55 joints), an unsupported dtype, a NaN or infinity,
// a parent or face index out of range, a kinematic tree other than SMPL-X's
// first 24 joints' (motion/kinematics.h kMuglParents) for joints 0..23.
// ResourceExhausted for members far larger than their headers promise
// (NpzReadOptions caps).
absl::StatusOr<SmplxBodyModel> ParseSmplxBodyModel(absl::string_view bytes,
                                                   absl::string_view source);

// Reads the file and parses it (ReadNpz's file errors, then the above).
absl::StatusOr<SmplxBodyModel> ReadSmplxBodyModel(const std::string& path);

}  // namespace mugl

#endif  // MUGL_MOTION_BODY_BODY_MODEL_H_
