#include "train/smplx_manifest.h"

#include <cmath>
#include <cstdint>

#include "absl/strings/ascii.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "motion/file_io.h"
#include "motion/status_macros.h"

namespace mugl {
namespace {

constexpr uint64_t kMaxManifestBytes = uint64_t{64} << 20;

bool IsNone(absl::string_view field) { return field.empty() || field == "-"; }

std::string JoinToBase(absl::string_view base_dir, absl::string_view path) {
  if (base_dir.empty() || path.front() == '/') return std::string(path);
  return JoinPath(std::string(base_dir), std::string(path));
}

}  // namespace

absl::StatusOr<std::vector<SmplxManifestEntry>> ParseSmplxManifest(
    absl::string_view text, absl::string_view source,
    absl::string_view base_dir) {
  std::vector<SmplxManifestEntry> entries;
  int line_number = 0;
  for (absl::string_view line : absl::StrSplit(text, '\n')) {
    ++line_number;
    auto fail = [&](absl::string_view what) {
      return absl::InvalidArgumentError(
          absl::StrCat(source, " line ", line_number, ": ", what));
    };
    if (line.size() > static_cast<size_t>(kSmplxManifestMaxLineBytes)) {
      return fail(
          absl::StrCat("longer than ", kSmplxManifestMaxLineBytes, " bytes"));
    }
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (absl::StripAsciiWhitespace(line).empty() || line.front() == '#') {
      continue;
    }
    if (entries.size() >= static_cast<size_t>(kSmplxManifestMaxSamples)) {
      return fail(
          absl::StrCat("more than ", kSmplxManifestMaxSamples, " samples"));
    }
    std::vector<absl::string_view> fields = absl::StrSplit(line, '\t');
    for (absl::string_view& field : fields) {
      field = absl::StripAsciiWhitespace(field);
    }
    if (fields.size() < 2 || fields.size() > 5) {
      return fail(absl::StrCat(
          "has ", fields.size(),
          " tab-separated fields; want class, person-1 file and optionally "
          "person-2 file, start and end seconds"));
    }
    for (absl::string_view field : fields) {
      if (field.find('\0') != absl::string_view::npos) {
        return fail("a field holds a NUL byte");
      }
    }
    SmplxManifestEntry entry;
    entry.line = line_number;
    entry.class_text = std::string(fields[0]);
    if (entry.class_text.empty()) return fail("the class is empty");
    if (IsNone(fields[1])) return fail("the person-1 file is missing");
    entry.person1 = JoinToBase(base_dir, fields[1]);
    if (fields.size() > 2 && !IsNone(fields[2])) {
      entry.person2 = JoinToBase(base_dir, fields[2]);
    }
    for (size_t i = 3; i < fields.size(); ++i) {
      if (IsNone(fields[i])) continue;
      const char* name = i == 3 ? "start" : "end";
      double value = 0;
      if (!absl::SimpleAtod(fields[i], &value) || !std::isfinite(value) ||
          value < 0) {
        return fail(absl::StrCat(name, " '", fields[i],
                                 "' is not a number of seconds >= 0"));
      }
      (i == 3 ? entry.start_seconds : entry.end_seconds) = value;
    }
    if (entry.end_seconds &&
        *entry.end_seconds <= entry.start_seconds.value_or(0.0)) {
      return fail(absl::StrCat("end ", *entry.end_seconds,
                               " s is not after the start ",
                               entry.start_seconds.value_or(0.0), " s"));
    }
    entries.push_back(std::move(entry));
  }
  if (entries.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(source, ": the manifest lists no sample"));
  }
  return entries;
}

absl::StatusOr<std::vector<SmplxManifestEntry>> ReadSmplxManifest(
    const std::string& path) {
  MUGL_ASSIGN_OR_RETURN(std::string text,
                        ReadWholeFile(path, kMaxManifestBytes));
  const size_t slash = path.rfind('/');
  const std::string base =
      slash == std::string::npos ? "" : path.substr(0, slash == 0 ? 1 : slash);
  return ParseSmplxManifest(text, path, base);
}

}  // namespace mugl
