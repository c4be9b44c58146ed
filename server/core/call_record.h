// How a finished call of either edge is counted: the protocol label ("grpc",
// "http"), the service ("mugl.v1.MotionGenerator"), the method and the name
// of its status code (the same upper-case names for both protocols: an HTTP
// call is counted by the code its HTTP status stands for).
//
// Who may call it: the core's calls and the edges' unary handlers.
// Stateless; thread-safe.
#ifndef MUGL_SERVER_CORE_CALL_RECORD_H_
#define MUGL_SERVER_CORE_CALL_RECORD_H_

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "absl/time/time.h"
#include "server/ops/metrics.h"

namespace mugl::server {

inline constexpr char kMotionServiceName[] = "mugl.v1.MotionGenerator";

// The canonical upper-case name of `code`, e.g. "INVALID_ARGUMENT" (gRPC's
// names, which absl's codes share); "UNKNOWN" for a number outside them.
absl::string_view StatusCodeName(absl::StatusCode code);

// mugl_requests_total and mugl_request_duration_seconds for one call of
// `method` on the motion service that started at `started`. Nothing when
// `metrics` is null.
void RecordCall(ServerMetrics* metrics, absl::string_view protocol,
                absl::string_view method, absl::StatusCode code,
                absl::Time started);

}  // namespace mugl::server

#endif  // MUGL_SERVER_CORE_CALL_RECORD_H_
