// The exit codes of mugl-client (and the gRPC status codes each one stands
// for), and plain-words descriptions of failed calls. docs/client.md and
// `mugl-client --help` list the same table.
//
// Who may call it: the client's commands and mugl-loadgen. Pure functions;
// thread-safe.
#ifndef MUGL_CLIENT_CLI_EXIT_CODE_H_
#define MUGL_CLIENT_CLI_EXIT_CODE_H_

#include <grpcpp/grpcpp.h>

#include <string>

#include "absl/strings/string_view.h"

namespace mugl::client {

enum ExitCode : int {
  kExitOk = 0,
  // Anything not listed below: INTERNAL, UNKNOWN, CANCELLED, DATA_LOSS,
  // files that cannot be written, a server answer the client cannot use.
  kExitOther = 1,
  // Bad command line: unknown option, missing value, bad choice.
  kExitUsage = 2,
  // The request was refused as invalid: INVALID_ARGUMENT, OUT_OF_RANGE,
  // FAILED_PRECONDITION, NOT_FOUND (e.g. an unknown class, a count above the
  // server's limit, a checkpoint that is missing or corrupt).
  kExitInvalidArgument = 3,
  // The server cannot be reached or cannot serve: UNAVAILABLE (not running,
  // no model loaded, draining), or health NOT_SERVING.
  kExitUnavailable = 4,
  // The server is overloaded: RESOURCE_EXHAUSTED (queue full).
  kExitOverloaded = 5,
  // No complete answer within --deadline: DEADLINE_EXCEEDED.
  kExitDeadline = 6,
  // Refused credentials: UNAUTHENTICATED, PERMISSION_DENIED.
  kExitAuth = 7,
};

// The exit code for a failed (non-OK) call's status code.
ExitCode ExitCodeFor(grpc::StatusCode code);

// The status code's name as gRPC spells it, e.g. "RESOURCE_EXHAUSTED".
std::string StatusCodeName(grpc::StatusCode code);

// One sentence saying what went wrong with `call` (e.g. "GetModelInfo") on
// `target`, in plain words, ending with the server's own message, e.g.
// "cannot reach a server at localhost:50051 (is mugl-server running
// there?): failed to connect to all addresses".
std::string DescribeFailure(absl::string_view call, absl::string_view target,
                            const grpc::Status& status);

// The table of exit codes, one "  N  meaning" line each, for --help.
std::string ExitCodeTable();

}  // namespace mugl::client

#endif  // MUGL_CLIENT_CLI_EXIT_CODE_H_
