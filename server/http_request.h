// What the HTTP API's handlers share: reading a GenerateRequest body (JSON
// content type, protobuf's JSON mapping, the deadline from `?timeout=` or a
// Request-Timeout header) and answering an error (the HTTP status for its
// code, Retry-After where a retry helps, the JSON error object).
//
// Who may call it: the HTTP API's handlers (http_api.cc, http_export.cc).
// Stateless; thread-safe.
#ifndef MUGL_SERVER_HTTP_REQUEST_H_
#define MUGL_SERVER_HTTP_REQUEST_H_

#include <httplib.h>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/time/time.h"
#include "mugl/v1/motion.pb.h"

namespace mugl::server {

// Answers `status` (not OK): HttpStatusForCode of its code, the error object,
// and Retry-After: 1 for RESOURCE_EXHAUSTED and UNAVAILABLE.
void SendHttpError(const absl::Status& status, httplib::Response& res);

struct HttpGenerateRequest {
  v1::GenerateRequest request;
  absl::Time deadline = absl::InfiniteFuture();
};

// The request in `req`'s body. On failure answers it on `res` (415 for a
// body not sent as application/json, 400 for bad JSON or a bad timeout) and
// returns the error.
absl::StatusOr<HttpGenerateRequest> ReadGenerateRequest(
    const httplib::Request& req, absl::Time now, httplib::Response& res);

}  // namespace mugl::server

#endif  // MUGL_SERVER_HTTP_REQUEST_H_
