// The HTTP status that stands for each canonical status code, and back: the
// one table the HTTP API (server/http/http_status.h: 400 INVALID_ARGUMENT, 404
// NOT_FOUND, 412 FAILED_PRECONDITION, 429 RESOURCE_EXHAUSTED, 503
// UNAVAILABLE, 504 DEADLINE_EXCEEDED, 500 INTERNAL, ...) and its clients
// (mugl-loadgen's HTTP mode) share. The codes are absl's, which have gRPC's
// numbers and names (absl::StatusCodeToString gives "INVALID_ARGUMENT").
//
// Who may call it: anyone. Pure; thread-safe.
#ifndef MUGL_MOTION_HTTP_STATUS_CODES_H_
#define MUGL_MOTION_HTTP_STATUS_CODES_H_

#include "absl/status/status.h"

namespace mugl {

// The HTTP status for `code` (200 for OK).
int HttpStatusForCode(absl::StatusCode code);

// The code an HTTP status stands for: what a server of this API means by it,
// and for statuses it does not send itself (a proxy's 502, a library's 413
// or 431) the nearest code. Below 400: OK.
absl::StatusCode CodeForHttpStatus(int http_status);

}  // namespace mugl

#endif  // MUGL_MOTION_HTTP_STATUS_CODES_H_
