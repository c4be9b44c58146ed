#include "motion/export/html_writer.h"

#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_replace.h"
#include "absl/strings/string_view.h"
#include "motion/export/export_context.h"
#include "motion/export/html_template.h"
#include "motion/export/json_writer.h"
#include "motion/export/yup_motion.h"
#include "motion/motion.h"

namespace mugl {

std::string HtmlEscape(absl::string_view text) {
  return absl::StrReplaceAll(text, {{"&", "&amp;"},
                                    {"<", "&lt;"},
                                    {">", "&gt;"},
                                    {"\"", "&quot;"},
                                    {"'", "&#39;"}});
}

absl::StatusOr<std::string> MotionToHtml(const Motion& motion,
                                         const ExportContext& context) {
  absl::Status status = ValidateExportContext(context);
  if (!status.ok()) return status;
  absl::StatusOr<Motion> yup = MotionInYUp(motion, context);
  if (!yup.ok()) return yup.status();
  yup->rotations.clear();  // the viewer draws joints only
  absl::StatusOr<MotionJson> doc = MotionToJson(*yup, context);
  if (!doc.ok()) return doc.status();
  // '<' only occurs inside JSON strings, where \u003c means the same; this
  // keeps "</script>" or "<!--" in a class name from ending the script.
  const std::string data = absl::StrReplaceAll(
      doc->dump(-1, ' ', false, MotionJson::error_handler_t::replace),
      {{"<", "\\u003c"}});
  const std::string title = HtmlEscape(absl::StrCat(
      ClassNameOf(motion.class_id, context), " \xc2\xb7 seed ", motion.seed,
      " \xc2\xb7 motion ", motion.index, " \xe2\x80\x94 MUGL"));
  return absl::StrReplaceAll(
      HtmlViewerTemplate(),
      {{kHtmlTitlePlaceholder, title}, {kHtmlDataPlaceholder, data}});
}

}  // namespace mugl
