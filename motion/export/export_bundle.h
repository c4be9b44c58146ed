// One download from the exporters' files (export_files.h): the server's HTTP
// export answers with one file, so several are sent as one zip:
//
//   absl::StatusOr<ExportFile> body = BundleExportFiles(
//       *std::move(files), ArchiveFileStem(motions, context));
//
// Pure; thread-safe.
#ifndef MUGL_MOTION_EXPORT_EXPORT_BUNDLE_H_
#define MUGL_MOTION_EXPORT_EXPORT_BUNDLE_H_

#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "motion/export/export_files.h"

namespace mugl {

// The media type of a bundle of several files.
inline constexpr char kZipMediaType[] = "application/zip";

// One file as is, or several as one zip named `<zip_stem>.zip`.
//
// The zip is SerializeStoredZip's (uncompressed, the files in order under
// their names, media type kZipMediaType). InvalidArgument for no files, for a
// `zip_stem` that is not a plain file name (empty, ".", "..", or holding '/',
// '\' or NUL; checked for one file too), and for file names a zip refuses
// (repeated, absolute, a ".." component; see SerializeStoredZip).
absl::StatusOr<ExportFile> BundleExportFiles(std::vector<ExportFile> files,
                                             absl::string_view zip_stem);

}  // namespace mugl

#endif  // MUGL_MOTION_EXPORT_EXPORT_BUNDLE_H_
