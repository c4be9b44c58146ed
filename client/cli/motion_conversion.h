// Turns the server's messages into the exporters' plain types: a
// mugl.v1.Motion into a mugl::Motion, and a mugl.v1.ModelInfo into the
// ExportContext mugl-sample would build from the same checkpoint's manifest
// (class names, joint names, rest pose and parents, model version), so that
// mugl-client and mugl-sample write identical files.
//
// Who may call it: mugl-client's commands (model_session.cc,
// timeline_assembly.cc, generate) and tests. Pure;
// thread-safe.
#ifndef MUGL_CLIENT_CLI_MOTION_CONVERSION_H_
#define MUGL_CLIENT_CLI_MOTION_CONVERSION_H_

#include "absl/status/statusor.h"
#include "motion/export/export_context.h"
#include "motion/motion.h"
#include "mugl/v1/motion.pb.h"

namespace mugl::client {

// The motion with its arrays copied. InvalidArgument if the array sizes do
// not match num_frames, num_people and num_joints (rotations may be empty),
// or num_people is not 1 or 2.
absl::StatusOr<Motion> MotionFromProto(const v1::Motion& message);

// InvalidArgument if the actions are not ids 0..n-1 in order, or the
// skeleton is not valid (MakeSkeleton) or does not match the joint names.
absl::StatusOr<ExportContext> ExportContextFromModelInfo(
    const v1::ModelInfo& info);

}  // namespace mugl::client

#endif  // MUGL_CLIENT_CLI_MOTION_CONVERSION_H_
