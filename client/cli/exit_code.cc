#include "client/cli/exit_code.h"

#include <string>

#include "absl/status/status.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"

namespace mugl::client {
namespace {

// Whether an UNAVAILABLE status comes from the channel (nothing answered)
// rather than from a server that answered "not now".
bool IsConnectionFailure(absl::string_view message) {
  return absl::StrContains(message, "failed to connect") ||
         absl::StrContains(message, "Connection refused") ||
         absl::StrContains(message, "DNS resolution failed") ||
         absl::StrContains(message, "connections to all backends failing") ||
         absl::StrContains(message, "Socket closed") ||
         absl::StrContains(message, "Connection reset") ||
         absl::StrContains(message, "handshake");
}

}  // namespace

ExitCode ExitCodeFor(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK:
      return kExitOk;
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::OUT_OF_RANGE:
    case grpc::StatusCode::FAILED_PRECONDITION:
    case grpc::StatusCode::NOT_FOUND:
      return kExitInvalidArgument;
    case grpc::StatusCode::UNAVAILABLE:
      return kExitUnavailable;
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return kExitOverloaded;
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return kExitDeadline;
    case grpc::StatusCode::UNAUTHENTICATED:
    case grpc::StatusCode::PERMISSION_DENIED:
      return kExitAuth;
    default:
      return kExitOther;
  }
}

std::string StatusCodeName(grpc::StatusCode code) {
  // gRPC's codes are the canonical codes, numbered as absl::StatusCode is.
  const int value = static_cast<int>(code);
  if (value < 0 ||
      value > static_cast<int>(absl::StatusCode::kUnauthenticated)) {
    return absl::StrCat("CODE_", value);
  }
  return absl::StatusCodeToString(static_cast<absl::StatusCode>(value));
}

std::string DescribeFailure(absl::string_view call, absl::string_view target,
                            const grpc::Status& status) {
  const std::string& message = status.error_message();
  const std::string said =
      message.empty() ? std::string() : absl::StrCat(": ", message);
  switch (status.error_code()) {
    case grpc::StatusCode::UNAVAILABLE:
      if (IsConnectionFailure(message)) {
        return absl::StrCat("cannot reach a server at ", target,
                            " (is mugl-server running there, and with TLS "
                            "only if --tls is given?)",
                            said);
      }
      return absl::StrCat("the server at ", target,
                          " cannot serve now (no model loaded yet, or "
                          "shutting down)",
                          said);
    case grpc::StatusCode::DEADLINE_EXCEEDED:
      return absl::StrCat("no complete answer from ", target,
                          " before the deadline (raise --deadline)", said);
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
      return absl::StrCat("the server at ", target,
                          " is overloaded (its queue is full); retry later or "
                          "ask for fewer motions",
                          said);
    case grpc::StatusCode::UNAUTHENTICATED:
      return absl::StrCat("the server at ", target,
                          " refused the credentials (give the right admin "
                          "token with --token or --token-file)",
                          said);
    case grpc::StatusCode::PERMISSION_DENIED:
      return absl::StrCat("the server at ", target, " does not allow this",
                          said);
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::OUT_OF_RANGE:
      return absl::StrCat("the server refused the request as invalid", said);
    case grpc::StatusCode::FAILED_PRECONDITION:
    case grpc::StatusCode::NOT_FOUND:
      return absl::StrCat("the server could not do it", said);
    case grpc::StatusCode::UNIMPLEMENTED:
      return absl::StrCat("the server at ", target, " does not offer ", call,
                          " (is it a mugl-server, and the right port?)", said);
    default:
      return absl::StrCat(call, " on ", target, " failed with ",
                          StatusCodeName(status.error_code()), said);
  }
}

std::string ExitCodeTable() {
  return "Exit codes:\n"
         "  0  success\n"
         "  1  other error (INTERNAL and other gRPC codes, files that cannot "
         "be written)\n"
         "  2  bad command line\n"
         "  3  invalid request: unknown class, bad count or viewpoint, "
         "missing or\n"
         "     corrupt checkpoint (INVALID_ARGUMENT, OUT_OF_RANGE, "
         "FAILED_PRECONDITION,\n"
         "     NOT_FOUND)\n"
         "  4  server unavailable: not running, unreachable, no model, "
         "draining,\n"
         "     health NOT_SERVING (UNAVAILABLE)\n"
         "  5  server overloaded, retry later (RESOURCE_EXHAUSTED)\n"
         "  6  deadline passed (DEADLINE_EXCEEDED)\n"
         "  7  credentials refused: wrong or missing admin token "
         "(UNAUTHENTICATED,\n"
         "     PERMISSION_DENIED)\n";
}

}  // namespace mugl::client
