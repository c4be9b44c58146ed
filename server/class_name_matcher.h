// Finds an action class by name, case-insensitively, and suggests the closest
// names (by edit distance) for a name that matches none. Built once per
// loaded model from its manifest's class names.
//
// Who may call it: request validation. Immutable after construction; every
// method is thread-safe.
#ifndef MUGL_SERVER_CLASS_NAME_MATCHER_H_
#define MUGL_SERVER_CLASS_NAME_MATCHER_H_

#include <optional>
#include <string>
#include <vector>

#include "absl/container/flat_hash_map.h"
#include "absl/strings/string_view.h"

namespace mugl::server {

class ClassNameMatcher {
 public:
  explicit ClassNameMatcher(const std::vector<std::string>& class_names);

  // The id of the class whose name equals `name` ignoring ASCII case and
  // leading and trailing whitespace, if any.
  std::optional<int> Find(absl::string_view name) const;

  // Up to `max_names` class names closest to `name` (case-insensitive
  // Levenshtein distance, ties in id order), closest first.
  std::vector<std::string> Closest(absl::string_view name, int max_names) const;

 private:
  std::vector<std::string> names_;
  std::vector<std::string> lower_names_;
  absl::flat_hash_map<std::string, int> id_by_lower_name_;
};

// Case-insensitive edit distance (insertions, deletions, substitutions).
int CaseInsensitiveEditDistance(absl::string_view a, absl::string_view b);

}  // namespace mugl::server

#endif  // MUGL_SERVER_CLASS_NAME_MATCHER_H_
