#include "client/cli/command_failure.h"

#include <string>

#include "absl/strings/cord.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/types/optional.h"

namespace mugl::client {
namespace {

// The payload holding the exit code, as decimal text.
constexpr absl::string_view kExitCodePayload = "mugl.client/exit_code";

}  // namespace

absl::Status WithExitCode(absl::Status status, ExitCode code) {
  status.SetPayload(kExitCodePayload, absl::Cord(absl::StrCat(code)));
  return status;
}

absl::Status UsageFailure(absl::string_view message) {
  return WithExitCode(absl::InvalidArgumentError(message), kExitUsage);
}

absl::Status CallFailure(absl::string_view call, absl::string_view target,
                         const grpc::Status& status) {
  // gRPC's codes are the canonical codes, numbered as absl::StatusCode is.
  return absl::Status(static_cast<absl::StatusCode>(status.error_code()),
                      DescribeFailure(call, target, status));
}

ExitCode ExitCodeOf(const absl::Status& status) {
  if (status.ok()) return kExitOk;
  const absl::optional<absl::Cord> attached =
      status.GetPayload(kExitCodePayload);
  int code = 0;
  if (attached.has_value() && absl::SimpleAtoi(std::string(*attached), &code)) {
    return static_cast<ExitCode>(code);
  }
  return ExitCodeFor(static_cast<grpc::StatusCode>(status.code()));
}

int ReportFailure(std::ostream& err, const absl::Status& status) {
  if (status.ok()) return kExitOk;
  err << kMessagePrefix << status.message() << "\n";
  return ExitCodeOf(status);
}

}  // namespace mugl::client
