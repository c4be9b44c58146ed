#include "motion/export/exporter.h"

#include <set>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"
#include "motion/export/bvh_writer.h"
#include "motion/export/export_context.h"
#include "motion/export/export_format.h"
#include "motion/export/file_stem.h"
#include "motion/export/frame_name.h"
#include "motion/export/html_writer.h"
#include "motion/export/json_writer.h"
#include "motion/export/motion_check.h"
#include "motion/export/npz_writer.h"
#include "motion/file_io.h"
#include "motion/motion.h"

namespace mugl {
namespace {

// Writes one export file; Internal (with the reason) if it cannot, as
// ExportMotions promises.
absl::Status WriteExportFile(const std::string& path, absl::string_view text) {
  absl::Status status = WriteFileAtomically(path, text);
  if (!status.ok()) return absl::InternalError(status.message());
  return absl::OkStatus();
}

// Everything that can be checked before writing.
absl::Status CheckAll(absl::Span<const Motion> motions, ExportFormat format,
                      const ExportContext& context) {
  absl::Status status = ValidateExportContext(context);
  if (!status.ok()) return status;
  for (const Motion& m : motions) {
    status = ValidateMotionForExport(m, context);
    if (!status.ok()) return status;
    if (format == ExportFormat::kBvh && m.rotations.empty()) {
      return absl::FailedPreconditionError(
          absl::StrCat("motion ", m.index,
                       ": BVH needs the joint rotations; generate with "
                       "rotations included"));
    }
    if (format == ExportFormat::kNpy && m.frame != motions[0].frame) {
      return absl::InvalidArgumentError(absl::StrCat(
          "motion ", m.index, " is in the ", CoordinateFrameName(m.frame),
          " frame and motion ", motions[0].index, " in the ",
          CoordinateFrameName(motions[0].frame),
          "; one archive holds motions of one frame"));
    }
  }
  std::set<std::string> names;
  for (const std::string& name : ExportFileNames(motions, format, context)) {
    if (!names.insert(name).second) {
      return absl::InvalidArgumentError(
          absl::StrCat("two motions would both be written to ", name,
                       " (same class, seed and index)"));
    }
  }
  return absl::OkStatus();
}

}  // namespace

std::vector<std::string> ExportFileNames(absl::Span<const Motion> motions,
                                         ExportFormat format,
                                         const ExportContext& context) {
  std::vector<std::string> names;
  if (motions.empty()) return names;
  const std::string extension(ExportFileExtension(format));
  switch (format) {
    case ExportFormat::kNpy:
      names.push_back(ArchiveFileStem(motions, context) + extension);
      break;
    case ExportFormat::kBvh:
      for (const Motion& m : motions) {
        for (std::string& name : BvhFileNames(m, context)) {
          names.push_back(std::move(name));
        }
      }
      break;
    case ExportFormat::kJson:
    case ExportFormat::kHtml:
      for (const Motion& m : motions) {
        names.push_back(MotionFileStem(m, context) + extension);
      }
      break;
  }
  return names;
}

absl::StatusOr<std::vector<std::string>> ExportMotions(
    absl::Span<const Motion> motions, ExportFormat format,
    const std::string& out_dir, const ExportContext& context) {
  std::vector<std::string> paths;
  if (motions.empty()) return paths;
  absl::Status status = CheckAll(motions, format, context);
  if (!status.ok()) return status;
  status = EnsureDirectory(out_dir);
  if (!status.ok()) return status;

  if (format == ExportFormat::kNpy) {
    const std::string path =
        JoinPath(out_dir, ArchiveFileStem(motions, context) +
                              std::string(ExportFileExtension(format)));
    status = WriteMotionsNpz(path, motions, context);
    if (!status.ok()) return status;
    paths.push_back(path);
    return paths;
  }
  for (const Motion& m : motions) {
    if (format == ExportFormat::kBvh) {
      const std::vector<std::string> names = BvhFileNames(m, context);
      for (int p = 0; p < m.num_people; ++p) {
        absl::StatusOr<std::string> text = MotionToBvh(m, context, p);
        if (!text.ok()) return text.status();
        const std::string path = JoinPath(out_dir, names[p]);
        status = WriteExportFile(path, *text);
        if (!status.ok()) return status;
        paths.push_back(path);
      }
      continue;
    }
    absl::StatusOr<std::string> text = format == ExportFormat::kJson
                                           ? MotionJsonText(m, context)
                                           : MotionToHtml(m, context);
    if (!text.ok()) return text.status();
    const std::string path =
        JoinPath(out_dir, MotionFileStem(m, context) +
                              std::string(ExportFileExtension(format)));
    status = WriteExportFile(path, *text);
    if (!status.ok()) return status;
    paths.push_back(path);
  }
  return paths;
}

}  // namespace mugl
