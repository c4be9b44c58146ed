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
  // Up to `max_names` names closest to `name` by case-insensitive edit
  // distance (ties in id order), closest first.
  std::vector<std::string> Closest(absl::string_view name, int max_names) const;

  // `text` as a class id (all digits, in range) or a name. InvalidArgument
  // naming `field` and, for an unknown name, the closest names.
  absl::StatusOr<int> Resolve(absl::string_view text,
                              absl::string_view field = "class") const;

 private:
  std::vector<std::string> names_;
  std::vector<std::string> folded_;
  absl::flat_hash_map<std::string, int> id_by_folded_;
};

// Edit distance (insertions, deletions, substitutions) ignoring ASCII case.
int CaseInsensitiveEditDistance(absl::string_view a, absl::string_view b);

}  // namespace mugl

#endif  // MUGL_MOTION_CLASS_LOOKUP_H_
