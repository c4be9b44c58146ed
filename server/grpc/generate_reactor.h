// One Generate call on gRPC's callback API: the gRPC transport of a
// core/generate_call.h GenerateCall, which owns the call's life (admission,
// validation, queueing, flow control, the state machine, metrics). The
// reactor only translates: a motion into a v1::Motion written with
// StartWrite (StartWriteAndFinish for the last, which ends the call OK), the
// core's Finish into Finish(grpc::Status), its Cancel into TryCancel, and
// gRPC's OnWriteDone, OnCancel and OnDone into the call's WriteDone,
// ClientCancelled and Done.
//
// Who may call it: the motion service creates one per call (Start) and hands
// it to gRPC. Thread-safe: gRPC callbacks and the scheduler's deliveries may
// arrive on different threads; the call serialises them. The reactor keeps
// itself alive until OnDone; the GenerateCall (which the scheduler may hold a
// little longer) never touches it after Done.
#ifndef MUGL_SERVER_GRPC_GENERATE_REACTOR_H_
#define MUGL_SERVER_GRPC_GENERATE_REACTOR_H_

#include <grpcpp/grpcpp.h>

#include <memory>
#include <string>

#include "mugl/v1/motion.pb.h"
#include "server/core/generate_call.h"
#include "server/core/serving_dependencies.h"

namespace mugl::server {

class GenerateReactor final : public grpc::ServerWriteReactor<v1::Motion>,
                              public CallTransport {
 public:
  // A reactor for the call, already queued or already finished with the
  // error that refused the request (UNAVAILABLE, INVALID_ARGUMENT,
  // NOT_FOUND, RESOURCE_EXHAUSTED).
  static grpc::ServerWriteReactor<v1::Motion>* Start(
      const ServingDependencies& deps, grpc::CallbackServerContext* context,
      const v1::GenerateRequest& request);

  // CallTransport (the call's Pump, outside its lock).
  bool StartWrite(const GenerateCall& call, const Motion& motion,
                  bool last) override;
  void Finish(const GenerateCall& call, const absl::Status& status) override;
  void Cancel() override;
  std::string peer() const override;

  // grpc::ServerWriteReactor.
  void OnWriteDone(bool ok) override;
  void OnCancel() override;
  void OnDone() override;

 private:
  GenerateReactor(const ServingDependencies& deps,
                  grpc::CallbackServerContext* context);

  grpc::CallbackServerContext* const context_;
  const std::shared_ptr<GenerateCall> call_;
  // The message being written; touched only by the one writer at a time
  // (the call has one write in flight, from StartWrite to OnWriteDone).
  v1::Motion message_;
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_GRPC_GENERATE_REACTOR_H_
