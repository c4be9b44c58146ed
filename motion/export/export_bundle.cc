#include "motion/export/export_bundle.h"

#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "motion/export/export_files.h"
#include "motion/status_macros.h"
#include "motion/zip_archive.h"

namespace mugl {

absl::StatusOr<ExportFile> BundleExportFiles(std::vector<ExportFile> files,
                                             absl::string_view zip_stem) {
  if (zip_stem.empty() || zip_stem == "." || zip_stem == ".." ||
      zip_stem.find_first_of(absl::string_view("/\\\0", 3)) !=
          absl::string_view::npos) {
    return absl::InvalidArgumentError(
        absl::StrCat("export bundle: '", absl::CHexEscape(zip_stem),
                     "' is not a plain file name for the zip"));
  }
  if (files.empty()) {
    return absl::InvalidArgumentError("export bundle: no files to bundle");
  }
  if (files.size() == 1) return std::move(files[0]);

  std::vector<std::pair<std::string, std::string>> entries;
  entries.reserve(files.size());
  for (ExportFile& file : files) {
    entries.emplace_back(std::move(file.name), std::move(file.bytes));
  }
  MUGL_ASSIGN_OR_RETURN(std::string zip, SerializeStoredZip(entries));
  return ExportFile{absl::StrCat(zip_stem, ".zip"), std::move(zip),
                    kZipMediaType};
}

}  // namespace mugl
