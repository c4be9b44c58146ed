// How exported files are named: "<class>_seed<seed>_<index>", e.g.
// "hugging_other_person_seed7_0003", with the class name reduced to
// [a-z0-9_]. Pure; thread-safe.
#ifndef MUGL_MOTION_EXPORT_FILE_STEM_H_
#define MUGL_MOTION_EXPORT_FILE_STEM_H_

#include <string>

#include "absl/strings/string_view.h"
#include "absl/types/span.h"
#include "motion/export/export_context.h"
#include "motion/motion.h"

namespace mugl {

// Lower-cases ASCII letters, keeps digits, turns every other run of bytes
// (spaces, punctuation, non-ASCII) into one '_', and trims '_' at both ends.
// "Hugging other person" -> "hugging_other_person", "put on a hat/cap" ->
// "put_on_a_hat_cap". Empty if nothing is left.
std::string SanitizeFileName(absl::string_view name);

// "<sanitised class name>_seed<seed>_<index, at least 4 digits>"; the class
// name is ClassNameOf(...), and "class_<id>" if it sanitises to nothing.
// A negative index is written as "m<digits>". ExportContext::file_stem, when
// set (a timeline's "timeline_seed<seed>"), instead.
std::string MotionFileStem(const Motion& motion, const ExportContext& context);

// The stem of the one archive holding `motions` (npy format): the motion's
// stem for one motion; "<class>_seed<seed>_<first>-<last>" when all share the
// class and seed (first and last index in the order given); otherwise
// "motions_<count>_<first stem>". "motions_0" for none.
std::string ArchiveFileStem(absl::Span<const Motion> motions,
                            const ExportContext& context);

}  // namespace mugl

#endif  // MUGL_MOTION_EXPORT_FILE_STEM_H_
