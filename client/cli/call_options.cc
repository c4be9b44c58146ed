#include "client/cli/call_options.h"

#include <chrono>
#include <cstdint>
#include <string>

#include "absl/status/status.h"
#include "motion/token_file.h"

namespace mugl::client {

absl::StatusOr<std::string> ResolveToken(const std::string& token,
                                         const std::string& token_file) {
  if (token_file.empty()) return token;
  if (!token.empty()) {
    return absl::InvalidArgumentError("give --token or --token-file, not both");
  }
  return ReadTokenFile(token_file, "--token-file");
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
