// The exporters' entry point, shared by mugl-client (motions from the server)
// and mugl-sample (motions from a local Generator), so both write identical
// files for the same motions and context:
//
//   absl::StatusOr<ExportContext> context = ExportContextFromManifest(m);
//   absl::StatusOr<std::vector<std::string>> paths =
//       ExportMotions(motions, ExportFormat::kBvh, "out", *context);
//
// Formats (docs/formats.md): JSON one "<stem>.json" per motion; NPY one
// "<archive stem>.npz" for all motions; BVH "<stem>.bvh" per one-person
// motion and "<stem>_p1.bvh", "<stem>_p2.bvh" per two-person motion; HTML one
// "<stem>.html" per motion; glTF one "<stem>.gltf" or "<stem>.glb" per motion
// (both people in one file). Stems are MotionFileStem / ArchiveFileStem
// (file_stem.h). Existing files of the same name are replaced. The same files
// in memory, without a folder: RenderExportFiles (export_files.h).
//
// Thread-safe for calls writing to different files; no shared state.
#ifndef MUGL_MOTION_EXPORT_EXPORTER_H_
#define MUGL_MOTION_EXPORT_EXPORTER_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "motion/export/export_context.h"
#include "motion/export/export_files.h"  // ExportFileNames, RenderExportFiles
#include "motion/export/export_format.h"
#include "motion/motion.h"

namespace mugl {

// Writes RenderExportFiles(...) into `out_dir` (created if missing), each
// file atomically, and returns the paths written ("<out_dir>/<name>"), in
// order: for each motion its file(s), or the one archive. No motions: nothing
// is written and the list is empty. Every motion is checked and every file
// rendered before any file is written: InvalidArgument
// (ValidateExportContext, ValidateMotionForExport, two motions with the same
// file name, motions of different frames in one archive), FailedPrecondition
// (BVH or glTF of a motion without rotations). Internal if a file cannot be
// written; files written before that stay.
absl::StatusOr<std::vector<std::string>> ExportMotions(
    absl::Span<const Motion> motions, ExportFormat format,
    const std::string& out_dir, const ExportContext& context);

}  // namespace mugl

#endif  // MUGL_MOTION_EXPORT_EXPORTER_H_
