#include "motion/class_lookup.h"

#include <algorithm>
#include <numeric>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace mugl {
namespace {

std::string Fold(absl::string_view s) {
  return absl::AsciiStrToLower(absl::StripAsciiWhitespace(s));
}

// The words of a folded name: its runs of ASCII letters and digits ("punch",
// "slap" in "punch_slap"; "meal", "snack" in "eat meal/snack").
std::vector<std::string> Words(absl::string_view folded) {
  std::vector<std::string> words;
  size_t i = 0;
  while (i < folded.size()) {
    while (i < folded.size() && !absl::ascii_isalnum(folded[i])) ++i;
    const size_t start = i;
    while (i < folded.size() && absl::ascii_isalnum(folded[i])) ++i;
    if (i > start) words.emplace_back(folded.substr(start, i - start));
  }
  return words;
}

// Whether a name's word `word` is one that the query's word `query` may mean:
// `word` starts with `query` ("hug" -> "hugging"), or the two share a prefix
// of at least 3 characters ("hugs" -> "hugging", "drinking" -> "drink").
// So a short name word ("a", "on") does not match every query word that starts
// with it ("apart", "one").
bool WordsMatch(absl::string_view query, absl::string_view word) {
  constexpr size_t kMinSharedPrefix = 3;
  if (absl::StartsWith(word, query)) return true;
  const size_t n = std::min(query.size(), word.size());
  size_t shared = 0;
  while (shared < n && query[shared] == word[shared]) ++shared;
  return shared >= kMinSharedPrefix;
}

struct WordMatches {
  int matched = 0;  // query words matching some word of the name
  int whole = 0;    // of them, query words equal to some word of the name
};

WordMatches MatchWords(const std::vector<std::string>& query_words,
                       const std::vector<std::string>& name_words) {
  WordMatches matches;
  for (const std::string& query : query_words) {
    if (std::find(name_words.begin(), name_words.end(), query) !=
        name_words.end()) {
      ++matches.matched;
      ++matches.whole;
    } else if (std::any_of(name_words.begin(), name_words.end(),
                           [&](const std::string& word) {
                             return WordsMatch(query, word);
                           })) {
      ++matches.matched;
    }
  }
  return matches;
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
  for (const std::string& folded : folded_) words_.push_back(Words(folded));
}

std::optional<int> ClassLookup::FindByName(absl::string_view name) const {
  auto it = id_by_folded_.find(Fold(name));
  if (it == id_by_folded_.end()) return std::nullopt;
  return it->second;
}

std::vector<std::string> ClassLookup::Closest(absl::string_view name,
                                              int max_names) const {
  const std::string folded = Fold(name);
  const std::vector<std::string> query_words = Words(folded);
  struct Scored {
    WordMatches words;  // more matched words first, then more whole ones
    int distance;       // then nearer first
    int id;             // then in id order
  };
  std::vector<Scored> scored;
  for (size_t i = 0; i < folded_.size(); ++i) {
    int distance = CaseInsensitiveEditDistance(folded, folded_[i]);
    // A name that contains the query (or the reverse) is a near miss.
    if (!folded.empty() && (folded_[i].find(folded) != std::string::npos ||
                            folded.find(folded_[i]) != std::string::npos)) {
      distance = std::min<int>(
          distance, std::abs(int(folded_[i].size()) - int(folded.size())) / 4);
    }
    scored.push_back(
        {MatchWords(query_words, words_[i]), distance, static_cast<int>(i)});
  }
  std::sort(scored.begin(), scored.end(), [](const Scored& a, const Scored& b) {
    if (a.words.matched != b.words.matched) {
      return a.words.matched > b.words.matched;
    }
    if (a.words.whole != b.words.whole) return a.words.whole > b.words.whole;
    if (a.distance != b.distance) return a.distance < b.distance;
    return a.id < b.id;
  });
  std::vector<std::string> out;
  for (int i = 0; i < max_names && i < static_cast<int>(scored.size()); ++i) {
    out.push_back(names_[scored[i].id]);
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
