// The one place where the server turns an absl::Status into the grpc::Status
// it sends (the codes are the same numbers; the message is kept). Every
// service returns errors through ToGrpcStatus.
//
// Who may call it: the server's services and reactors. Stateless; thread-safe.
#ifndef MUGL_SERVER_GRPC_STATUS_UTIL_H_
#define MUGL_SERVER_GRPC_STATUS_UTIL_H_

#include <grpcpp/support/status.h>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"

namespace mugl::server {

// The gRPC status with the same code and message. Codes without a gRPC
// counterpart (none today) become UNKNOWN.
grpc::Status ToGrpcStatus(const absl::Status& status);

// The canonical upper-case name of a gRPC code, e.g. "INVALID_ARGUMENT", as
// used in metric labels and logs; "UNKNOWN" for a number outside gRPC's codes.
absl::string_view GrpcCodeName(grpc::StatusCode code);

}  // namespace mugl::server

#endif  // MUGL_SERVER_GRPC_STATUS_UTIL_H_
