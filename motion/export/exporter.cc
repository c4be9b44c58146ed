#include "motion/export/exporter.h"

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"
#include "motion/export/export_context.h"
#include "motion/export/export_files.h"
#include "motion/export/export_format.h"
#include "motion/file_io.h"
#include "motion/motion.h"
#include "motion/status_macros.h"

namespace mugl {
namespace {

// Writes one export file; Internal (with the reason) if it cannot, as
// ExportMotions promises.
absl::Status WriteExportFile(const std::string& path, absl::string_view text) {
  absl::Status status = WriteFileAtomically(path, text);
  if (!status.ok()) return absl::InternalError(status.message());
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<std::vector<std::string>> ExportMotions(
    absl::Span<const Motion> motions, ExportFormat format,
    const std::string& out_dir, const ExportContext& context) {
  std::vector<std::string> paths;
  MUGL_ASSIGN_OR_RETURN(const std::vector<ExportFile> files,
                        RenderExportFiles(motions, format, context));
  if (files.empty()) return paths;
  MUGL_RETURN_IF_ERROR(EnsureDirectory(out_dir));
  for (const ExportFile& file : files) {
    const std::string path = JoinPath(out_dir, file.name);
    MUGL_RETURN_IF_ERROR(WriteExportFile(path, file.bytes));
    paths.push_back(path);
  }
  return paths;
}

}  // namespace mugl
