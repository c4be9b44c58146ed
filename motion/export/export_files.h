// The exporters' files in memory: the names, bytes and media types of the
// files ExportMotions (exporter.h) writes, for callers that send them
// elsewhere (the server's HTTP export) rather than into a folder:
//
//   absl::StatusOr<std::vector<ExportFile>> files =
//       RenderExportFiles(motions, ExportFormat::kBvh, context);
//
// File names and formats are those of exporter.h and docs/formats.md.
// Pure functions; thread-safe, no shared state.
#ifndef MUGL_MOTION_EXPORT_EXPORT_FILES_H_
#define MUGL_MOTION_EXPORT_EXPORT_FILES_H_

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "motion/export/export_context.h"
#include "motion/export/export_format.h"
#include "motion/motion.h"

namespace mugl {

// One exported file.
struct ExportFile {
  std::string name;        // without folder, e.g. "hugging_seed7_0000.json"
  std::string bytes;       // the file's whole contents
  std::string media_type;  // ExportMediaType(format), or "application/zip"
};

// The names (without folder) ExportMotions would write, in order: for each
// motion its file(s), or the one archive. Empty for no motions.
std::vector<std::string> ExportFileNames(absl::Span<const Motion> motions,
                                         ExportFormat format,
                                         const ExportContext& context);

// The files ExportMotions would write, with their bytes, in the same order
// and names (ExportFileNames). No motions: an empty list. Every motion is
// checked first, as ExportMotions does: InvalidArgument
// (ValidateExportContext, ValidateMotionForExport, two motions with the same
// file name, motions of different frames in one archive), FailedPrecondition
// (BVH or glTF of a motion without rotations).
absl::StatusOr<std::vector<ExportFile>> RenderExportFiles(
    absl::Span<const Motion> motions, ExportFormat format,
    const ExportContext& context);

}  // namespace mugl

#endif  // MUGL_MOTION_EXPORT_EXPORT_FILES_H_
