// What the HTTP API's handlers share: reading a GenerateRequest body (JSON
// content type, protobuf's JSON mapping, the deadline from `?timeout=` or a
// Request-Timeout header) and the response for an error (the HTTP status
// for its code, Retry-After where a retry helps, the JSON error object).
//
// Who may call it: the HTTP API's handlers (http_api.cc, http_export.cc,
// http_generate_stream.cc). Stateless; thread-safe.
#ifndef MUGL_SERVER_HTTP_HTTP_REQUEST_H_
#define MUGL_SERVER_HTTP_HTTP_REQUEST_H_

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "mugl/v1/motion.pb.h"
#include "server/http/http_message.h"

namespace mugl::server {

// The response for `status` (not OK): HttpStatusForCode of its code, the
// error object, and Retry-After: 1 for RESOURCE_EXHAUSTED and UNAVAILABLE.
HttpResponse HttpErrorResponse(const absl::Status& status);

struct HttpGenerateRequest {
  v1::GenerateRequest request;
  absl::Time deadline = absl::InfiniteFuture();
};

// The request in `req`'s body, or the error to answer: 415 (with
// INVALID_ARGUMENT) for a body not sent as application/json, 400 for bad
// JSON or a bad timeout. `*error_response` is set on failure.
absl::StatusOr<HttpGenerateRequest> ReadGenerateRequest(
    const HttpRequest& req, absl::Time now, HttpResponse* error_response);

// The same for any request message: `req`'s JSON body into `message`, its
// deadline into `*deadline`; errors as ReadGenerateRequest.
absl::Status ReadJsonRequest(const HttpRequest& req, absl::Time now,
                             google::protobuf::Message* message,
                             absl::Time* deadline,
                             HttpResponse* error_response);

}  // namespace mugl::server

#endif  // MUGL_SERVER_HTTP_HTTP_REQUEST_H_
