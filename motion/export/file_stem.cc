#include "motion/export/file_stem.h"

#include <cstdint>
#include <string>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"
#include "motion/export/export_context.h"
#include "motion/motion.h"

namespace mugl {
namespace {

std::string IndexText(int64_t index) {
  if (index < 0) {
    // -index overflows for INT64_MIN; go through uint64_t.
    const uint64_t magnitude = 0 - static_cast<uint64_t>(index);
    return absl::StrFormat("m%04u", magnitude);
  }
  return absl::StrFormat("%04d", index);
}

std::string ClassStem(int class_id, const ExportContext& context) {
  std::string stem = SanitizeFileName(ClassNameOf(class_id, context));
  if (stem.empty()) stem = SanitizeFileName(absl::StrCat("class_", class_id));
  return stem;
}

}  // namespace

std::string SanitizeFileName(absl::string_view name) {
  std::string out;
  bool pending_separator = false;
  for (char c : name) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
    const bool keep = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9');
    if (!keep) {
      pending_separator = true;
      continue;
    }
    if (pending_separator && !out.empty()) out.push_back('_');
    pending_separator = false;
    out.push_back(c);
  }
  return out;
}

std::string MotionFileStem(const Motion& motion, const ExportContext& context) {
  if (!context.file_stem.empty()) return context.file_stem;
  return absl::StrCat(ClassStem(motion.class_id, context), "_seed", motion.seed,
                      "_", IndexText(motion.index));
}

std::string ArchiveFileStem(absl::Span<const Motion> motions,
                            const ExportContext& context) {
  if (motions.empty()) return "motions_0";
  if (motions.size() == 1) return MotionFileStem(motions[0], context);
  bool same = true;
  for (const Motion& m : motions) {
    same =
        same && m.class_id == motions[0].class_id && m.seed == motions[0].seed;
  }
  if (same) {
    return absl::StrCat(ClassStem(motions[0].class_id, context), "_seed",
                        motions[0].seed, "_", IndexText(motions[0].index), "-",
                        IndexText(motions.back().index));
  }
  return absl::StrCat("motions_", motions.size(), "_",
                      MotionFileStem(motions[0], context));
}

}  // namespace mugl
