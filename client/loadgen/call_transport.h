// How a load run sends one attempt of a request: over gRPC (grpc_transport.h)
// or over HTTP/1.1 (http_transport.h). The runner (load_runner.h) only knows
// this interface; both transports record the motions they read in the
// request's RequestRecord and end each attempt with a grpc::Status (an HTTP
// outcome mapped to the gRPC code the server's error object names).
//
// Who may call it: LoadRunner. Implementations are thread-safe: StartAttempt
// may be called from any thread, also from within a DoneCallback.
#ifndef MUGL_CLIENT_LOADGEN_CALL_TRANSPORT_H_
#define MUGL_CLIENT_LOADGEN_CALL_TRANSPORT_H_

#include <grpcpp/support/status.h>

#include <functional>

#include "absl/time/time.h"
#include "client/loadgen/request_record.h"
#include "mugl/v1/motion.pb.h"

namespace mugl::loadgen {

class CallTransport {
 public:
  using DoneCallback =
      std::function<void(RequestRecord* record, const grpc::Status& status)>;

  virtual ~CallTransport() = default;

  // Sends `request` to target `target` (an index into LoadOptions::targets)
  // within `deadline`; `connection_hint` picks one of the target's
  // connections where the transport has several. `record` must outlive the
  // attempt and have BeginAttempt called. `done` runs once, on a transport
  // thread, when the attempt is over.
  virtual void StartAttempt(int target, int64_t connection_hint,
                            const v1::GenerateRequest& request,
                            absl::Duration deadline, RequestRecord* record,
                            DoneCallback done) = 0;
};

}  // namespace mugl::loadgen

#endif  // MUGL_CLIENT_LOADGEN_CALL_TRANSPORT_H_
