#include "client/cli/call_options.h"

#include <chrono>
#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "motion/file_io.h"

namespace mugl::client {
namespace {

// A token is a few dozen bytes; anything near this is not a token file.
constexpr uint64_t kMaxTokenFileBytes = uint64_t{1} << 20;

}  // namespace

absl::StatusOr<std::string> ResolveToken(const std::string& token,
                                         const std::string& token_file) {
  if (token_file.empty()) return token;
  if (!token.empty()) {
    return absl::InvalidArgumentError("give --token or --token-file, not both");
  }
  absl::StatusOr<std::string> text =
      ReadWholeFile(token_file, kMaxTokenFileBytes);
  if (!text.ok()) {
    // Not a regular file, or too large: the file is wrong, not missing.
    const absl::StatusCode code =
        text.status().code() == absl::StatusCode::kInvalidArgument
            ? absl::StatusCode::kInvalidArgument
            : absl::StatusCode::kNotFound;
    return absl::Status(
        code, absl::StrCat("--token-file: cannot read \"", token_file, "\" (",
                           text.status().message(), ")"));
  }
  std::string stripped(absl::StripAsciiWhitespace(*text));
  if (stripped.empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat("--token-file: \"", token_file, "\" is empty"));
  }
  return stripped;
}

void ConfigureContext(const CallOptions& options,
                      grpc::ClientContext* context) {
  if (options.deadline_seconds > 0) {
    context->set_deadline(std::chrono::system_clock::now() +
                          std::chrono::microseconds(static_cast<int64_t>(
                              options.deadline_seconds * 1e6)));
  }
  if (!options.token.empty()) {
    context->AddMetadata("authorization", "Bearer " + options.token);
  }
}

}  // namespace mugl::client
