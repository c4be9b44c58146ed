// A body shape for the exporters: betas fitted so that an SMPL-X body model's
// joints match a checkpoint's rest joints, the shaped rest mesh, and its
// skinning weights folded onto the 24 joints the model rotates. Built once
// (FitBodyShape) from a SmplxBodyModel and the checkpoint's skeleton; an
// immutable value afterwards, shared between threads by the exporters
// (ExportContext::body).
#ifndef MUGL_MOTION_BODY_BODY_SHAPE_H_
#define MUGL_MOTION_BODY_BODY_SHAPE_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "motion/body/body_model.h"
#include "motion/kinematics.h"

namespace mugl {

// The most influences per vertex the glTF export carries (two JOINTS/WEIGHTS
// sets of four).
inline constexpr int kMaxSkinInfluences = 8;

struct BodyShape {
  std::string model_source;   // SmplxBodyModel::source
  std::vector<double> betas;  // num_betas shape coefficients
  // J(betas) for the first 24 joints (24 * 3), SMPL-X's own frame (y up,
  // facing +z), exactly as the smplx package computes them from these betas
  // (J_regressor applied to v_template + shapedirs * betas; no translation).
  // The SMPL-X export's rest joints and the mesh's bind pose.
  std::vector<double> rest_joints;
  // Fit quality against the checkpoint's rest joints after the best
  // translation (which the fit solves for and then drops): metres.
  double fit_rms_m = 0;
  double fit_max_m = 0;
  // The ridge the fit added to its normal equations, relative to their
  // largest diagonal element: 0 when they were well posed (num_betas <= 69
  // and independent shape directions), else 1e-9 (FitBodyShape).
  double fit_ridge = 0;
  // The shaped rest mesh (v_template + shapedirs * betas), V * 3, float.
  std::vector<float> rest_vertices;
  std::vector<int32_t> faces;  // F * 3
  // Per vertex kMaxSkinInfluences joint indices (0..23) and weights (summing
  // to 1; unused slots joint 0 weight 0): the model's 55-joint weights with
  // joints 24..54 (right eye, hands: no rotation from MUGL, so exactly rigid
  // with their nearest ancestor among 0..23) added to that ancestor, then the
  // largest kMaxSkinInfluences kept and renormalised.
  std::vector<uint8_t> skin_joints;  // V * kMaxSkinInfluences
  std::vector<float> skin_weights;   // V * kMaxSkinInfluences
  int max_influences_used = 0;       // the largest nonzero count, <= 8
  double dropped_weight_max = 0;     // largest weight mass dropped per vertex
};

// Fits `num_betas` (1 .. the model's shape columns, at most 300) betas to
// `skeleton`'s rest pose (24 joints, SMPL-X's orientation as skeleton.npy)
// by linear least squares through J_regressor and shapedirs, with a free
// translation; returns the shape. InvalidArgument if the skeleton is not 24
// joints or num_betas is out of range.
//
// The translation is eliminated exactly (centring over the 24 joints), which
// leaves 72 - 3 = 69 independent equations; the betas solve the normal
// equations by Cholesky in double. With more betas than that, or shape
// directions that do not move the joints independently, the normal matrix
// is singular and a ridge of 1e-9 times its largest diagonal element is
// added (BodyShape::fit_ridge), which picks nearly the smallest betas among
// the best fits. Thread-safe (pure).
absl::StatusOr<BodyShape> FitBodyShape(const SmplxBodyModel& model,
                                       const Skeleton& skeleton, int num_betas);

// Linear blend skinning of the shape's rest mesh: `local_rotmats` holds 24
// row-major 3x3 rotations (each relative to its parent, the root's to the
// world) and `translation` the offset the smplx package calls transl (the
// posed root joint sits at rest_joints[0] + translation). Writes V * 3
// positions into `vertices_out` (resized). No pose-corrective blend shapes
// (posedirs): glTF skinning cannot carry them; see docs/formats.md.
// Joint transforms follow smplx: G_0 = [R_0 | J_0], G_j = G_parent [R_j |
// J_j - J_parent] (kMuglParents, J = rest_joints); a vertex is
// sum_k w_k (G_k rotation (v - J_k) + G_k translation) + translation,
// computed in double. Thread-safe (pure).
void SkinBodyShape(const BodyShape& shape, const float* local_rotmats,
                   const float translation[3],
                   std::vector<float>* vertices_out);

}  // namespace mugl

#endif  // MUGL_MOTION_BODY_BODY_SHAPE_H_
