// Tests of client/cli/command_failure.h: the exit code a command's failure
// carries, and the one line it prints.
#include "client/cli/command_failure.h"

#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include <sstream>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "client/cli/exit_code.h"

namespace mugl::client {
namespace {

TEST(CommandFailureTest, OkExitsZeroAndPrintsNothing) {
  std::ostringstream err;
  EXPECT_EQ(ReportFailure(err, absl::OkStatus()), kExitOk);
  EXPECT_EQ(err.str(), "");
}

TEST(CommandFailureTest, UsageFailureExits2) {
  const absl::Status status = UsageFailure("--class: give a class id or name");
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ExitCodeOf(status), kExitUsage);
  std::ostringstream err;
  EXPECT_EQ(ReportFailure(err, status), kExitUsage);
  EXPECT_EQ(err.str(), "mugl-client: --class: give a class id or name\n");
}

TEST(CommandFailureTest, AttachedExitCodeWinsOverTheStatusCode) {
  const absl::Status status =
      WithExitCode(absl::NotFoundError("cannot write"), kExitOther);
  EXPECT_EQ(status.code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(status.message(), "cannot write");
  EXPECT_EQ(ExitCodeOf(status), kExitOther);
}

TEST(CommandFailureTest, WithoutAnAttachedCodeTheGrpcMappingApplies) {
  EXPECT_EQ(ExitCodeOf(absl::InvalidArgumentError("x")), kExitInvalidArgument);
  EXPECT_EQ(ExitCodeOf(absl::UnavailableError("x")), kExitUnavailable);
  EXPECT_EQ(ExitCodeOf(absl::ResourceExhaustedError("x")), kExitOverloaded);
  EXPECT_EQ(ExitCodeOf(absl::DeadlineExceededError("x")), kExitDeadline);
  EXPECT_EQ(ExitCodeOf(absl::UnauthenticatedError("x")), kExitAuth);
  EXPECT_EQ(ExitCodeOf(absl::InternalError("x")), kExitOther);
}

TEST(CommandFailureTest, CallFailureKeepsTheCodeAndDescribesTheCall) {
  const grpc::Status refused(grpc::StatusCode::OUT_OF_RANGE, "count: 300");
  const absl::Status status = CallFailure("Generate", "host:1", refused);
  EXPECT_EQ(status.code(), absl::StatusCode::kOutOfRange);
  EXPECT_EQ(status.message(), DescribeFailure("Generate", "host:1", refused));
  EXPECT_EQ(ExitCodeOf(status), kExitInvalidArgument);
}

TEST(CommandFailureTest, AMessageOfTwoLinesIsPrintedAsItIs) {
  std::ostringstream err;
  ReportFailure(err, absl::NotFoundError(
                         absl::StrCat("first\n", kMessagePrefix, "second")));
  EXPECT_EQ(err.str(), "mugl-client: first\nmugl-client: second\n");
}

}  // namespace
}  // namespace mugl::client
