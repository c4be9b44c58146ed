// Finds an action class by id or by name (case-insensitive, surrounding
// spaces ignored) among a checkpoint's class names, and suggests the closest
// names for a name that matches none. Used by the tools, the client and the
// server's request validation. Immutable after construction; thread-safe.
#ifndef MUGL_MOTION_CLASS_LOOKUP_H_
#define MUGL_MOTION_CLASS_LOOKUP_H_

#include <optional>
#include <string>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace mugl {

class ClassLookup {
 public:
  explicit ClassLookup(std::vector<std::string> class_names);

  int size() const { return static_cast<int>(names_.size()); }
  const std::string& name(int id) const { return names_[id]; }

  // The id whose name equals `name` ignoring ASCII case and surrounding
  // whitespace.
  std::optional<int> FindByName(absl::string_view name) const;
  // Up to `max_names` names closest to `name`, closest first, ignoring ASCII
  // case. A word of a name (a run of letters and digits) matches a word of
  // `name` when it starts with it ("hug" -> "hugging") or the two share a
  // prefix of at least 3 characters ("hugs" -> "hugging"). Names with more of
  // `name`'s words matched come first, so any name sharing a word or such a
  // prefix with `name` comes before one sharing none; then those with more
  // of them matched by an equal word ("cap" -> "hat_cap" before
  // "capitulate"); then nearer by edit distance (a name containing `name`,
  // or contained in it, counts as a near miss: its length difference / 4);
  // ties in id order.
  std::vector<std::string> Closest(absl::string_view name, int max_names) const;

  // `text` as a class id (all digits, in range) or a name. InvalidArgument
  // naming `field` and, for an unknown name, the closest names.
  absl::StatusOr<int> Resolve(absl::string_view text,
                              absl::string_view field = "class") const;

 private:
  std::vector<std::string> names_;
  std::vector<std::string> folded_;
  std::vector<std::vector<std::string>> words_;  // of each folded_ name
  absl::flat_hash_map<std::string, int> id_by_folded_;
};

// Edit distance (insertions, deletions, substitutions) ignoring ASCII case.
int CaseInsensitiveEditDistance(absl::string_view a, absl::string_view b);

}  // namespace mugl

#endif  // MUGL_MOTION_CLASS_LOOKUP_H_
