// A gRPC call's deadline as the core wants it: the client's deadline as an
// absl::Time (InfiniteFuture when it set none), and the code a cancellation
// reported by OnCancel stands for (DEADLINE_EXCEEDED once the deadline has
// passed, else CANCELLED).
//
// Who may call it: the streaming reactors (generate_reactor.h,
// timeline_reactor.h). Stateless; thread-safe.
#ifndef MUGL_SERVER_GRPC_CALL_DEADLINE_H_
#define MUGL_SERVER_GRPC_CALL_DEADLINE_H_

#include <grpcpp/grpcpp.h>

#include "absl/status/status.h"
#include "absl/time/time.h"

namespace mugl::server {

absl::Time CallDeadline(const grpc::CallbackServerContext& context);

absl::StatusCode CancellationCode(const grpc::CallbackServerContext& context);

}  // namespace mugl::server

#endif  // MUGL_SERVER_GRPC_CALL_DEADLINE_H_
