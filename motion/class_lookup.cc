#include "motion/class_lookup.h"

#include <algorithm>
#include <numeric>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace mugl {
namespace {

std::string Fold(absl::string_view s) {
  return absl::AsciiStrToLower(absl::StripAsciiWhitespace(s));
}

}  // namespace

int CaseInsensitiveEditDistance(absl::string_view a, absl::string_view b) {
  std::vector<int> row(b.size() + 1);
  std::iota(row.begin(), row.end(), 0);
  for (size_t i = 1; i <= a.size(); ++i) {
    int diagonal = row[0];
    row[0] = static_cast<int>(i);
    for (size_t j = 1; j <= b.size(); ++j) {
      const int above = row[j];
      const bool same =
          absl::ascii_tolower(a[i - 1]) == absl::ascii_tolower(b[j - 1]);
      row[j] =
          std::min({row[j] + 1, row[j - 1] + 1, diagonal + (same ? 0 : 1)});
      diagonal = above;
    }
  }
  return row[b.size()];
}

ClassLookup::ClassLookup(std::vector<std::string> class_names)
    : names_(std::move(class_names)) {
  for (size_t i = 0; i < names_.size(); ++i) {
    folded_.push_back(Fold(names_[i]));
    id_by_folded_.emplace(folded_.back(), static_cast<int>(i));
  }
}

std::optional<int> ClassLookup::FindByName(absl::string_view name) const {
  auto it = id_by_folded_.find(Fold(name));
  if (it == id_by_folded_.end()) return std::nullopt;
  return it->second;
}

std::vector<std::string> ClassLookup::Closest(absl::string_view name,
                                              int max_names) const {
  const std::string folded = Fold(name);
  std::vector<std::pair<int, int>> scored;  // (distance, id)
  for (size_t i = 0; i < folded_.size(); ++i) {
    int distance = CaseInsensitiveEditDistance(folded, folded_[i]);
    // A name that contains the query (or the reverse) is a near miss.
    if (!folded.empty() && (folded_[i].find(folded) != std::string::npos ||
                            folded.find(folded_[i]) != std::string::npos)) {
      distance = std::min<int>(
          distance, std::abs(int(folded_[i].size()) - int(folded.size())) / 4);
    }
    scored.emplace_back(distance, static_cast<int>(i));
  }
  std::stable_sort(scored.begin(), scored.end());
  std::vector<std::string> out;
  for (int i = 0; i < max_names && i < static_cast<int>(scored.size()); ++i) {
    out.push_back(names_[scored[i].second]);
  }
  return out;
}

absl::StatusOr<int> ClassLookup::Resolve(absl::string_view text,
                                         absl::string_view field) const {
  const absl::string_view trimmed = absl::StripAsciiWhitespace(text);
  int id = 0;
  if (!trimmed.empty() &&
      std::all_of(trimmed.begin(), trimmed.end(), absl::ascii_isdigit) &&
      absl::SimpleAtoi(trimmed, &id)) {
    if (id < size()) return id;
    return absl::InvalidArgumentError(
        absl::StrCat(field, ": class id ", trimmed, " is out of range [0, ",
                     size() - 1, "]"));
  }
  if (std::optional<int> found = FindByName(trimmed)) return *found;
  return absl::InvalidArgumentError(
      absl::StrCat(field, ": unknown class '", trimmed, "'; closest: '",
                   absl::StrJoin(Closest(trimmed, 3), "', '"), "'"));
}

}  // namespace mugl
