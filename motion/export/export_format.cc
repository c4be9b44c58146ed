#include "motion/export/export_format.h"

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"

namespace mugl {

absl::StatusOr<ExportFormat> ParseExportFormat(absl::string_view name) {
  const std::string lower =
      absl::AsciiStrToLower(absl::StripAsciiWhitespace(name));
  if (lower == "json") return ExportFormat::kJson;
  if (lower == "npy" || lower == "npz") return ExportFormat::kNpy;
  if (lower == "bvh") return ExportFormat::kBvh;
  if (lower == "html") return ExportFormat::kHtml;
  if (lower == "gltf") return ExportFormat::kGltf;
  if (lower == "glb") return ExportFormat::kGlb;
  if (lower == "smplx" || lower == "smpl-x") return ExportFormat::kSmplx;
  return absl::InvalidArgumentError(
      absl::StrCat("unknown export format \"", name,
                   "\"; choose json, npy, bvh, html, gltf, glb or smplx"));
}

absl::string_view ExportFormatName(ExportFormat format) {
  switch (format) {
    case ExportFormat::kJson:
      return "json";
    case ExportFormat::kNpy:
      return "npy";
    case ExportFormat::kBvh:
      return "bvh";
    case ExportFormat::kHtml:
      return "html";
    case ExportFormat::kGltf:
      return "gltf";
    case ExportFormat::kGlb:
      return "glb";
    case ExportFormat::kSmplx:
      return "smplx";
  }
  return "unknown";
}

absl::string_view ExportFileExtension(ExportFormat format) {
  switch (format) {
    case ExportFormat::kJson:
      return ".json";
    case ExportFormat::kNpy:
      return ".npz";
    case ExportFormat::kBvh:
      return ".bvh";
    case ExportFormat::kHtml:
      return ".html";
    case ExportFormat::kGltf:
      return ".gltf";
    case ExportFormat::kGlb:
      return ".glb";
    case ExportFormat::kSmplx:
      return ".npz";
  }
  return "";
}

absl::string_view ExportMediaType(ExportFormat format) {
  switch (format) {
    case ExportFormat::kJson:
      return "application/json";
    case ExportFormat::kNpy:
      return "application/octet-stream";
    case ExportFormat::kBvh:
      return "text/plain; charset=utf-8";
    case ExportFormat::kHtml:
      return "text/html; charset=utf-8";
    case ExportFormat::kGltf:
      return "model/gltf+json";
    case ExportFormat::kGlb:
      return "model/gltf-binary";
    case ExportFormat::kSmplx:
      return "application/octet-stream";
  }
  return "application/octet-stream";
}

}  // namespace mugl
