#include "server/class_name_matcher.h"

#include <algorithm>
#include <numeric>
#include <utility>

#include "absl/strings/ascii.h"

namespace mugl::server {

ClassNameMatcher::ClassNameMatcher(const std::vector<std::string>& class_names)
    : names_(class_names) {
  lower_names_.reserve(names_.size());
  for (size_t id = 0; id < names_.size(); ++id) {
    std::string lower =
        absl::AsciiStrToLower(absl::StripAsciiWhitespace(names_[id]));
    id_by_lower_name_.emplace(lower, static_cast<int>(id));  // first one wins
    lower_names_.push_back(std::move(lower));
  }
}

std::optional<int> ClassNameMatcher::Find(absl::string_view name) const {
  const std::string lower =
      absl::AsciiStrToLower(absl::StripAsciiWhitespace(name));
  auto it = id_by_lower_name_.find(lower);
  if (it == id_by_lower_name_.end()) return std::nullopt;
  return it->second;
}

std::vector<std::string> ClassNameMatcher::Closest(absl::string_view name,
                                                   int max_names) const {
  const std::string lower =
      absl::AsciiStrToLower(absl::StripAsciiWhitespace(name));
  std::vector<std::pair<int, size_t>> ranked;  // (distance, id)
  ranked.reserve(lower_names_.size());
  for (size_t id = 0; id < lower_names_.size(); ++id) {
    ranked.emplace_back(CaseInsensitiveEditDistance(lower, lower_names_[id]),
                        id);
  }
  const size_t n =
      std::min(ranked.size(), static_cast<size_t>(std::max(0, max_names)));
  std::partial_sort(ranked.begin(), ranked.begin() + n, ranked.end());
  std::vector<std::string> closest;
  closest.reserve(n);
  for (size_t i = 0; i < n; ++i) closest.push_back(names_[ranked[i].second]);
  return closest;
}

int CaseInsensitiveEditDistance(absl::string_view a, absl::string_view b) {
  std::vector<int> previous(b.size() + 1);
  std::vector<int> current(b.size() + 1);
  std::iota(previous.begin(), previous.end(), 0);
  for (size_t i = 1; i <= a.size(); ++i) {
    current[0] = static_cast<int>(i);
    const char ca = absl::ascii_tolower(static_cast<unsigned char>(a[i - 1]));
    for (size_t j = 1; j <= b.size(); ++j) {
      const char cb = absl::ascii_tolower(static_cast<unsigned char>(b[j - 1]));
      current[j] = std::min({previous[j] + 1, current[j - 1] + 1,
                             previous[j - 1] + (ca == cb ? 0 : 1)});
    }
    std::swap(previous, current);
  }
  return previous[b.size()];
}

}  // namespace mugl::server
