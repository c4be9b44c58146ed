// The HTTP status <-> code table the HTTP API and its clients share.
#include "motion/http_status_codes.h"

#include "gtest/gtest.h"

namespace mugl {
namespace {

TEST(HttpStatusCodesTest, EveryCodeHasItsHttpStatusAndBack) {
  EXPECT_EQ(HttpStatusForCode(absl::StatusCode::kOk), 200);
  EXPECT_EQ(HttpStatusForCode(absl::StatusCode::kInvalidArgument), 400);
  EXPECT_EQ(HttpStatusForCode(absl::StatusCode::kNotFound), 404);
  EXPECT_EQ(HttpStatusForCode(absl::StatusCode::kFailedPrecondition), 412);
  EXPECT_EQ(HttpStatusForCode(absl::StatusCode::kResourceExhausted), 429);
  EXPECT_EQ(HttpStatusForCode(absl::StatusCode::kUnavailable), 503);
  EXPECT_EQ(HttpStatusForCode(absl::StatusCode::kDeadlineExceeded), 504);
  EXPECT_EQ(HttpStatusForCode(absl::StatusCode::kInternal), 500);
  EXPECT_EQ(HttpStatusForCode(absl::StatusCode::kUnauthenticated), 401);
  EXPECT_EQ(HttpStatusForCode(absl::StatusCode::kPermissionDenied), 403);
  EXPECT_EQ(HttpStatusForCode(absl::StatusCode::kUnimplemented), 501);
  EXPECT_EQ(HttpStatusForCode(absl::StatusCode::kCancelled), 499);
  // And back, for what the library answers itself.
  for (absl::StatusCode code :
       {absl::StatusCode::kInvalidArgument, absl::StatusCode::kNotFound,
        absl::StatusCode::kFailedPrecondition,
        absl::StatusCode::kResourceExhausted, absl::StatusCode::kUnavailable,
        absl::StatusCode::kDeadlineExceeded, absl::StatusCode::kInternal}) {
    EXPECT_EQ(CodeForHttpStatus(HttpStatusForCode(code)), code)
        << absl::StatusCodeToString(code);
  }
  EXPECT_EQ(CodeForHttpStatus(413), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(CodeForHttpStatus(431), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(CodeForHttpStatus(502), absl::StatusCode::kUnavailable);
  EXPECT_EQ(CodeForHttpStatus(418), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(CodeForHttpStatus(599), absl::StatusCode::kInternal);
  EXPECT_EQ(CodeForHttpStatus(204), absl::StatusCode::kOk);
}

}  // namespace
}  // namespace mugl
