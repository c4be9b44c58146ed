#include "motion/export/export_files.h"

#include <set>
#include <string>
#include <utility>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/types/span.h"
#include "motion/export/bvh_writer.h"
#include "motion/export/export_context.h"
#include "motion/export/export_format.h"
#include "motion/export/file_stem.h"
#include "motion/export/frame_name.h"
#include "motion/export/gltf_writer.h"
#include "motion/export/html_writer.h"
#include "motion/export/json_writer.h"
#include "motion/export/motion_check.h"
#include "motion/export/npz_writer.h"
#include "motion/export/smplx_writer.h"
#include "motion/motion.h"
#include "motion/status_macros.h"

namespace mugl {
namespace {

// Everything that can be checked before rendering.
absl::Status CheckAll(absl::Span<const Motion> motions, ExportFormat format,
                      const ExportContext& context) {
  absl::Status status = ValidateExportContext(context);
  if (!status.ok()) return status;
  for (const Motion& m : motions) {
    status = ValidateMotionForExport(m, context);
    if (!status.ok()) return status;
    if (format == ExportFormat::kBvh) {
      MUGL_RETURN_IF_ERROR(RequireRotations(m, "BVH"));
    }
    if (format == ExportFormat::kGltf || format == ExportFormat::kGlb) {
      MUGL_RETURN_IF_ERROR(RequireRotations(m, "glTF"));
    }
    if (format == ExportFormat::kSmplx) {
      MUGL_RETURN_IF_ERROR(RequireRotations(m, "SMPL-X"));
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

// The one file of motion `m` in a one-file-per-motion format.
absl::StatusOr<std::string> RenderOneFile(const Motion& m, ExportFormat format,
                                          const ExportContext& context) {
  switch (format) {
    case ExportFormat::kJson:
      return MotionJsonText(m, context);
    case ExportFormat::kHtml:
      return MotionToHtml(m, context);
    case ExportFormat::kGltf:
      return MotionToGltf(m, context);
    case ExportFormat::kGlb:
      return MotionToGlb(m, context);
    case ExportFormat::kNpy:
    case ExportFormat::kBvh:
    case ExportFormat::kSmplx:
      break;
  }
  return absl::InternalError("not a one-file-per-motion format");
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
    case ExportFormat::kSmplx:
      for (const Motion& m : motions) {
        for (std::string& name : SmplxFileNames(m, context)) {
          names.push_back(std::move(name));
        }
      }
      break;
    case ExportFormat::kJson:
    case ExportFormat::kHtml:
    case ExportFormat::kGltf:
    case ExportFormat::kGlb:
      for (const Motion& m : motions) {
        names.push_back(MotionFileStem(m, context) + extension);
      }
      break;
  }
  return names;
}

absl::StatusOr<std::vector<ExportFile>> RenderExportFiles(
    absl::Span<const Motion> motions, ExportFormat format,
    const ExportContext& context) {
  std::vector<ExportFile> files;
  if (motions.empty()) return files;
  MUGL_RETURN_IF_ERROR(CheckAll(motions, format, context));
  const std::string media_type(ExportMediaType(format));
  const std::string extension(ExportFileExtension(format));

  if (format == ExportFormat::kNpy) {
    MUGL_ASSIGN_OR_RETURN(std::string bytes,
                          SerializeMotionsNpz(motions, context));
    files.push_back({ArchiveFileStem(motions, context) + extension,
                     std::move(bytes), media_type});
    return files;
  }
  for (const Motion& m : motions) {
    if (format == ExportFormat::kBvh) {
      std::vector<std::string> names = BvhFileNames(m, context);
      for (int p = 0; p < m.num_people; ++p) {
        MUGL_ASSIGN_OR_RETURN(std::string text, MotionToBvh(m, context, p));
        files.push_back({std::move(names[p]), std::move(text), media_type});
      }
      continue;
    }
    if (format == ExportFormat::kSmplx) {
      std::vector<std::string> names = SmplxFileNames(m, context);
      for (int p = 0; p < m.num_people; ++p) {
        MUGL_ASSIGN_OR_RETURN(std::string bytes,
                              MotionToSmplxNpz(m, context, p));
        files.push_back({std::move(names[p]), std::move(bytes), media_type});
      }
      continue;
    }
    MUGL_ASSIGN_OR_RETURN(std::string text, RenderOneFile(m, format, context));
    files.push_back(
        {MotionFileStem(m, context) + extension, std::move(text), media_type});
  }
  return files;
}

}  // namespace mugl
