#include "client/cli/class_resolution.h"

#include <algorithm>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"

namespace mugl::client {
namespace {

constexpr int kSuggestions = 3;

bool AllDigits(absl::string_view text) {
  return !text.empty() && std::all_of(text.begin(), text.end(), [](char c) {
    return absl::ascii_isdigit(c);
  });
}

// Why `text` names no class, in plain words with the closest names.
std::string UnknownClassMessage(const ClassLookup& classes,
                                absl::string_view text, absl::string_view field,
                                const absl::Status& resolved) {
  if (AllDigits(text)) return std::string(resolved.message());
  std::vector<std::string> closest = classes.Closest(text, kSuggestions);
  std::string message =
      absl::StrCat(field, ": no class is called \"", text, "\"");
  if (!closest.empty()) {
    absl::StrAppend(&message, "; did you mean \"",
                    absl::StrJoin(closest, "\", \""), "\"?");
  }
  absl::StrAppend(&message, " (mugl-client actions lists them all)");
  return message;
}

}  // namespace

ClassLookup ClassesOf(const v1::ModelInfo& info) {
  std::vector<std::string> names;
  for (const v1::Action& action : info.actions())
    names.push_back(action.name());
  return ClassLookup(std::move(names));
}

ResolvedClass ResolveClassText(const ClassLookup& classes,
                               absl::string_view text,
                               absl::string_view field) {
  const std::string class_text(absl::StripAsciiWhitespace(text));
  ResolvedClass resolved;
  absl::StatusOr<int> class_id = classes.Resolve(class_text, field);
  if (class_id.ok()) {
    resolved.class_id = *class_id;
    return resolved;
  }
  resolved.unknown =
      UnknownClassMessage(classes, class_text, field, class_id.status());
  if (AllDigits(class_text) && class_text.size() < 10) {
    resolved.class_id = std::stoi(class_text);
  } else {
    resolved.class_name = class_text;
  }
  return resolved;
}

}  // namespace mugl::client
