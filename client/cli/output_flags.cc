#include "client/cli/output_flags.h"

#include <memory>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "client/cli/command_failure.h"
#include "client/cli/exit_code.h"
#include "motion/export/export_body.h"
#include "motion/export/exporter.h"

namespace mugl::client {

absl::StatusOr<ExportFormat> ValidateOutputFlags(const OutputFlags& flags) {
  absl::StatusOr<ExportFormat> format = ParseExportFormat(flags.format);
  if (!format.ok()) {
    return UsageFailure(absl::StrCat("--format: ", format.status().message()));
  }
  if (*format == ExportFormat::kBvh && flags.no_rotations) {
    return UsageFailure(
        "--no-rotations: BVH files are made of rotations; leave it out with "
        "--format bvh");
  }
  if ((*format == ExportFormat::kGltf || *format == ExportFormat::kGlb) &&
      flags.no_rotations) {
    return UsageFailure(
        "--no-rotations: glTF animations are made of rotations; leave it out "
        "with --format gltf or glb");
  }
  if (*format == ExportFormat::kSmplx && flags.no_rotations) {
    return UsageFailure(
        "--no-rotations: SMPL-X parameters are rotations; leave it out with "
        "--format smplx");
  }
  if (flags.smplx_up != "z" && flags.smplx_up != "y") {
    return UsageFailure("--smplx-up: choose z (AMASS) or y (SMPL-X's own)");
  }
  if (!flags.body_model.empty() && *format != ExportFormat::kSmplx &&
      *format != ExportFormat::kGltf && *format != ExportFormat::kGlb) {
    return UsageFailure(
        "--body-model: only --format smplx, gltf and glb use a body model");
  }
  if (flags.num_betas < 1 || flags.num_betas > 300) {
    return UsageFailure("--num-betas: give 1 to 300");
  }
  return *format;
}

absl::StatusOr<std::optional<SmplxBodyModel>> ReadBodyModelFlag(
    const OutputFlags& flags) {
  if (flags.body_model.empty()) return std::nullopt;
  absl::StatusOr<SmplxBodyModel> model = ReadSmplxBodyModel(flags.body_model);
  if (!model.ok()) {
    return UsageFailure(
        absl::StrCat("--body-model: ", model.status().message()));
  }
  return std::optional<SmplxBodyModel>(*std::move(model));
}

v1::CoordinateFrame RequestedFrame(const OutputFlags& flags) {
  return flags.frame == "y-up" ? v1::COORDINATE_FRAME_Y_UP_CENTERED
                               : v1::COORDINATE_FRAME_CAMERA;
}

absl::Status ApplyExportFlags(const OutputFlags& flags,
                              const std::optional<SmplxBodyModel>& body_model,
                              ExportContext* context, std::ostream& err) {
  context->smplx_up = flags.smplx_up == "y" ? SmplxUpAxis::kY : SmplxUpAxis::kZ;
  if (!body_model.has_value()) return absl::OkStatus();
  absl::StatusOr<std::shared_ptr<const BodyShape>> body =
      FitBodyForExport(*body_model, context->skeleton, flags.num_betas);
  if (!body.ok()) {
    return UsageFailure(
        absl::StrCat("--body-model: ", body.status().message()));
  }
  context->body = *std::move(body);
  err << kMessagePrefix << DescribeBodyFit(*context->body) << "\n";
  return absl::OkStatus();
}

absl::StatusOr<std::vector<std::string>> WriteExportFiles(
    absl::Span<const Motion> motions, ExportFormat format,
    const std::string& out_dir, const ExportContext& context) {
  absl::StatusOr<std::vector<std::string>> written =
      ExportMotions(motions, format, out_dir, context);
  if (!written.ok()) {
    return WithExitCode(absl::Status(written.status().code(),
                                     absl::StrCat("cannot write the files: ",
                                                  written.status().message())),
                        kExitOther);
  }
  return written;
}

}  // namespace mugl::client
