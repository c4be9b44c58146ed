// The file formats the exporters write, their names as given on command lines
// ("json", "npy", "bvh", "html", "gltf", "glb", "smplx"), their file extensions
// and media types. Pure; thread-safe.
#ifndef MUGL_MOTION_EXPORT_EXPORT_FORMAT_H_
#define MUGL_MOTION_EXPORT_EXPORT_FORMAT_H_

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace mugl {

enum class ExportFormat {
  kJson,   // one .json per motion
  kNpy,    // one .npz archive for all motions
  kBvh,    // one .bvh per motion and person
  kHtml,   // one self-contained .html viewer per motion
  kGltf,   // one glTF 2.0 .gltf (JSON, embedded buffer) per motion
  kGlb,    // one binary glTF 2.0 .glb per motion
  kSmplx,  // one SMPL-X parameter .npz per motion and person (AMASS layout)
};

// "json", "npy" (or "npz"), "bvh", "html", "gltf", "glb", "smplx", in any case,
// surrounding spaces ignored. InvalidArgument listing the choices otherwise.
absl::StatusOr<ExportFormat> ParseExportFormat(absl::string_view name);

// "json", "npy", "bvh", "html", "gltf", "glb", "smplx".
absl::string_view ExportFormatName(ExportFormat format);

// The extension of the files written, with its dot: ".json", ".npz", ".bvh",
// ".html", ".gltf", ".glb", ".npz" (SMPL-X).
absl::string_view ExportFileExtension(ExportFormat format);

// The media type of the files written, for HTTP's Content-Type:
// "application/json", "application/octet-stream" (.npz: a zip that numpy,
// not an unzip tool, is meant to open), "text/plain; charset=utf-8" (BVH is
// ASCII text), "text/html; charset=utf-8", "model/gltf+json",
// "model/gltf-binary" (the registered glTF media types),
// "application/octet-stream" (SMPL-X .npz).
absl::string_view ExportMediaType(ExportFormat format);

}  // namespace mugl

#endif  // MUGL_MOTION_EXPORT_EXPORT_FORMAT_H_
