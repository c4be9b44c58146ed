// J(betas): the rest joints of an SMPL-X body model for given shape
// coefficients, as the smplx package computes them (J_regressor applied to
// v_template + shapedirs[..., :n] betas), for the first 24 joints (the MUGL
// skeleton). mugl-dataset uses it for motion files that carry betas but not
// their rest joints (AMASS). Kept apart from body_shape.h (the exporters'
// fitted shape) so the two grow independently.
//
// Pure function on an immutable SmplxBodyModel; thread-safe, never throws.
#ifndef MUGL_MOTION_BODY_SHAPE_JOINTS_H_
#define MUGL_MOTION_BODY_SHAPE_JOINTS_H_

#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "motion/body/body_model.h"

namespace mugl {

// The number of shape (not expression) columns of the model's shapedirs, as
// the smplx package reads them: 300 when the model has at least 300 columns
// (SMPL-X v1.1: 300 shape + 100 expression), else at most 10 (older files:
// 10 shape + 10 expression).
int SmplxShapeColumns(const SmplxBodyModel& model);

// J(betas) for joints 0..23, 24 * 3 doubles, SMPL-X's own frame (y up,
// facing +z), no translation. Betas beyond SmplxShapeColumns(model) must be
// zero (files often pad them); InvalidArgument otherwise, or if a beta is
// not finite, or if the model's arrays do not have the sizes its fields
// state.
absl::StatusOr<std::vector<double>> SmplxShapeJoints(
    const SmplxBodyModel& model, absl::Span<const double> betas);

}  // namespace mugl

#endif  // MUGL_MOTION_BODY_SHAPE_JOINTS_H_
