#include "motion/token_file.h"

#include <cstdint>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "motion/file_io.h"

namespace mugl {
namespace {

// A token is a few dozen bytes; anything near this is not a token file.
constexpr uint64_t kMaxTokenFileBytes = uint64_t{1} << 20;

}  // namespace

absl::StatusOr<std::string> ReadTokenFile(const std::string& path,
                                          absl::string_view what) {
  absl::StatusOr<std::string> content = ReadWholeFile(path, kMaxTokenFileBytes);
  if (!content.ok()) {
    // Not a regular file, or too large: the file is wrong, not missing.
    const absl::StatusCode code =
        content.status().code() == absl::StatusCode::kInvalidArgument
            ? absl::StatusCode::kInvalidArgument
            : absl::StatusCode::kNotFound;
    return absl::Status(code,
                        absl::StrCat(what, " \"", path, "\" cannot be read (",
                                     content.status().message(), ")"));
  }
  const std::string token(absl::StripAsciiWhitespace(*content));
  if (token.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(what, " \"", path, "\" is empty"));
  }
  for (char c : token) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u <= ' ' || u == 0x7f) {
      return absl::InvalidArgumentError(absl::StrCat(
          what, " \"", path,
          "\": the token must not contain whitespace or control characters"));
    }
  }
  return token;
}

}  // namespace mugl
