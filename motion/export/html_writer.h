// The HTML export: one self-contained page per motion that animates it
// (html_template.h describes the page). The motion is embedded as its JSON
// document (json_writer.h) in the y-up frame, without rotations; the page
// needs no network access.
//
// Used by ExportMotions (exporter.h). Pure; thread-safe.
#ifndef MUGL_MOTION_EXPORT_HTML_WRITER_H_
#define MUGL_MOTION_EXPORT_HTML_WRITER_H_

#include <string>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "motion/export/export_context.h"
#include "motion/motion.h"

namespace mugl {

// The page for `motion` (converted to y-up if it is in the camera frame).
// Errors: ValidateExportContext, ValidateMotionForExport.
absl::StatusOr<std::string> MotionToHtml(const Motion& motion,
                                         const ExportContext& context);

// `text` with & < > " ' replaced by HTML character references.
std::string HtmlEscape(absl::string_view text);

}  // namespace mugl

#endif  // MUGL_MOTION_EXPORT_HTML_WRITER_H_
