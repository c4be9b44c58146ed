// The output flags mugl-client's generate and timeline commands share
// (--viewpoint, --frame, --upsample, --no-rotations, --format, --smplx-up,
// --body-model, --num-betas, --out), their checks before any call (the
// usage errors, exit 2), and what they do to the export once the server's
// model is known: the SMPL-X up axis and the user's body fitted to the
// model's skeleton; and the files written with the exporters, whose failure
// exits 1.
//
// Who may call it: the client's commands (generate_command.cc,
// timeline_command.cc). Pure, except WriteExportFiles (files in --out);
// thread-safe.
#ifndef MUGL_CLIENT_CLI_OUTPUT_FLAGS_H_
#define MUGL_CLIENT_CLI_OUTPUT_FLAGS_H_

#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "motion/body/body_model.h"
#include "motion/export/export_context.h"
#include "motion/export/export_format.h"
#include "motion/motion.h"
#include "mugl/v1/motion.pb.h"

namespace mugl::client {

struct OutputFlags {
  int viewpoint = 0;
  std::string frame = "camera";  // camera | y-up
  bool upsample = false;
  // Rotations are requested unless this is set (as mugl-sample); BVH, glTF
  // and SMPL-X need them.
  bool no_rotations = false;
  std::string format = "json";  // json | npy | bvh | html | gltf | glb | smplx
  std::string smplx_up = "z";   // z (AMASS) | y (SMPL-X's own), --format smplx
  // The user's SMPL-X model file (--body-model), for smplx, gltf and glb:
  // betas fitted to the model's skeleton, bodies skinned in glTF.
  std::string body_model;
  int num_betas = 10;  // betas fitted with --body-model
  std::string out_dir = ".";
};

// The export format, or a usage failure (command_failure.h) naming the flag:
// an unknown --format; --no-rotations with bvh, gltf, glb or smplx; a bad
// --smplx-up; --body-model with another format; --num-betas outside 1..300.
absl::StatusOr<ExportFormat> ValidateOutputFlags(const OutputFlags& flags);

// The user's body model, read before any call so a bad file costs no
// generation; nullopt without --body-model. A usage failure if it cannot be
// read.
absl::StatusOr<std::optional<SmplxBodyModel>> ReadBodyModelFlag(
    const OutputFlags& flags);

// --frame as the request's enum.
v1::CoordinateFrame RequestedFrame(const OutputFlags& flags);

// Sets context->smplx_up and, with a body model, context->body (fitted to
// context->skeleton; says how well on `err`). A usage failure if the body
// cannot be fitted.
absl::Status ApplyExportFlags(const OutputFlags& flags,
                              const std::optional<SmplxBodyModel>& body_model,
                              ExportContext* context, std::ostream& err);

// ExportMotions into flags.out_dir; a failure exits 1 ("cannot write the
// files: ...").
absl::StatusOr<std::vector<std::string>> WriteExportFiles(
    absl::Span<const Motion> motions, ExportFormat format,
    const std::string& out_dir, const ExportContext& context);

}  // namespace mugl::client

#endif  // MUGL_CLIENT_CLI_OUTPUT_FLAGS_H_
