// How the HTTP API reports a status: the JSON error object the body or a
// stream's last line carries, {"code": "INVALID_ARGUMENT", "message": "count:
// 0 is out of ..."}, and when a retry helps. The HTTP status that stands for
// each code is motion/http_status_codes.h's table (shared with clients).
// The one place where the HTTP side turns an absl::Status into what it sends,
// as status_util.h is for gRPC.
//
// Who may call it: the HTTP API. Stateless; thread-safe.
#ifndef MUGL_SERVER_HTTP_HTTP_STATUS_H_
#define MUGL_SERVER_HTTP_HTTP_STATUS_H_

#include <string>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace mugl::server {

// {"code":"<NAME>","message":"<message>"}, valid JSON for any message bytes
// (invalid UTF-8 is replaced).
std::string ErrorObjectJson(absl::StatusCode code, absl::string_view message);
inline std::string ErrorObjectJson(const absl::Status& status) {
  return ErrorObjectJson(status.code(), status.message());
}

// Seconds a client should wait before retrying `code` (Retry-After), or 0
// for codes that should not be retried as they are.
int RetryAfterSeconds(absl::StatusCode code);

}  // namespace mugl::server

#endif  // MUGL_SERVER_HTTP_HTTP_STATUS_H_
