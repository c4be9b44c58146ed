#include "client/cli/call_options.h"

#include <chrono>
#include <fstream>
#include <sstream>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"

namespace mugl::client {

absl::StatusOr<std::string> ResolveToken(const std::string& token,
                                         const std::string& token_file) {
  if (token_file.empty()) return token;
  if (!token.empty()) {
    return absl::InvalidArgumentError("give --token or --token-file, not both");
  }
  std::ifstream in(token_file, std::ios::binary);
  if (!in) {
    return absl::NotFoundError(
        absl::StrCat("--token-file: cannot read \"", token_file, "\""));
  }
  std::stringstream text;
  text << in.rdbuf();
  std::string stripped(absl::StripAsciiWhitespace(text.str()));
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
