// Per-call settings of mugl-client's RPCs: the deadline and, for the admin
// service, the bearer token (read from --token or --token-file).
//
// Who may call it: the client's commands. Stateless; thread-safe.
#ifndef MUGL_CLIENT_CLI_CALL_OPTIONS_H_
#define MUGL_CLIENT_CLI_CALL_OPTIONS_H_

#include <grpcpp/grpcpp.h>

#include <string>

#include "absl/status/statusor.h"

namespace mugl::client {

struct CallOptions {
  // Seconds from the call's start; 0 or less: no deadline.
  double deadline_seconds = 60;
  // Sent as "authorization: Bearer <token>" when not empty.
  std::string token;
};

// The token given directly, or read from `token_file` by the server's rules
// (motion/token_file.h: surrounding whitespace removed). InvalidArgument
// when both are given, or the file is empty, holds whitespace or control
// characters inside the token, is not a regular file or is over 1 MiB;
// NotFound when it cannot be read.
absl::StatusOr<std::string> ResolveToken(const std::string& token,
                                         const std::string& token_file);

// Applies `options` to a fresh context.
void ConfigureContext(const CallOptions& options, grpc::ClientContext* context);

}  // namespace mugl::client

#endif  // MUGL_CLIENT_CLI_CALL_OPTIONS_H_
