// A mugl-client command's failure as an absl::Status that also carries the
// process exit code (exit_code.h), so that a command's steps return
// absl::Status and the command maps the first failure to its exit code and
// message in one place (ReportFailure). A status without an attached exit
// code stands for the gRPC code it has (ExitCodeFor).
//
// Who may call it: the client's commands. Pure functions; thread-safe.
#ifndef MUGL_CLIENT_CLI_COMMAND_FAILURE_H_
#define MUGL_CLIENT_CLI_COMMAND_FAILURE_H_

#include <grpcpp/grpcpp.h>

#include <ostream>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "client/cli/exit_code.h"

namespace mugl::client {

// How every line mugl-client writes to stderr starts.
inline constexpr absl::string_view kMessagePrefix = "mugl-client: ";

// `status` (not OK) that exits with `code`.
absl::Status WithExitCode(absl::Status status, ExitCode code);

// A bad command line (exit 2): InvalidArgument with `message`.
absl::Status UsageFailure(absl::string_view message);

// The failed `call` on `target`: the call's code, DescribeFailure's message.
absl::Status CallFailure(absl::string_view call, absl::string_view target,
                         const grpc::Status& status);

// kExitOk for OK; else the exit code attached by WithExitCode, or
// ExitCodeFor the status code.
ExitCode ExitCodeOf(const absl::Status& status);

// Unless `status` is OK, writes kMessagePrefix, its message and a newline to
// `err` (a message of several lines as it is); returns ExitCodeOf(status).
int ReportFailure(std::ostream& err, const absl::Status& status);

}  // namespace mugl::client

#endif  // MUGL_CLIENT_CLI_COMMAND_FAILURE_H_
