// The gRPC transport of a load run: Generate calls on the callback API
// (generate_call.h), spread over each target's channels.
//
// Who may call it: mugl_loadgen_main.cc, LoadRunner and tests. Thread-safe
// (the stubs are; the object is immutable after construction).
#ifndef MUGL_CLIENT_LOADGEN_GRPC_TRANSPORT_H_
#define MUGL_CLIENT_LOADGEN_GRPC_TRANSPORT_H_

#include <grpcpp/grpcpp.h>

#include <memory>
#include <vector>

#include "client/loadgen/call_transport.h"
#include "mugl/v1/motion.grpc.pb.h"

namespace mugl::loadgen {

class GrpcTransport final : public CallTransport {
 public:
  // `channels[t]` serve target t (one or more connections each).
  explicit GrpcTransport(
      const std::vector<std::vector<std::shared_ptr<grpc::Channel>>>& channels);

  void StartAttempt(int target, int64_t connection_hint,
                    const v1::GenerateRequest& request, absl::Duration deadline,
                    RequestRecord* record, DoneCallback done) override;

 private:
  // stubs_[target][connection]
  std::vector<std::vector<std::unique_ptr<v1::MotionGenerator::Stub>>> stubs_;
};

}  // namespace mugl::loadgen

#endif  // MUGL_CLIENT_LOADGEN_GRPC_TRANSPORT_H_
