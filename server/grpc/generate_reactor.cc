#include "server/grpc/generate_reactor.h"

#include "absl/time/clock.h"
#include "server/core/proto_conversion.h"
#include "server/core/tsan_annotations.h"
#include "server/grpc/call_deadline.h"
#include "server/grpc/status_util.h"
#include "server/ops/metrics.h"

namespace mugl::server {

grpc::ServerWriteReactor<v1::Motion>* GenerateReactor::Start(
    const ServingDependencies& deps, grpc::CallbackServerContext* context,
    const v1::GenerateRequest& request) {
  // Freed by OnDone.
  auto* reactor = new GenerateReactor(deps, context);
  reactor->call_->Start(request, CallDeadline(*context));
  return reactor;
}

GenerateReactor::GenerateReactor(const ServingDependencies& deps,
                                 grpc::CallbackServerContext* context)
    : context_(context),
      call_(GenerateCall::Create(deps, kGrpcProtocol, "Generate", this)) {}

bool GenerateReactor::StartWrite(const GenerateCall& call, const Motion& motion,
                                 bool last) {
  const GenerationRequest& request = call.request();
  MotionToProto(motion, call.model(), request.viewpoint, request.options,
                &message_);
  // gRPC serializes message_ in StartWrite and is done with it before
  // OnWriteDone or OnDone, after which the next write rewrites it or the
  // reactor is freed: an ordering TSan cannot see (tsan_annotations.h).
  MUGL_TSAN_RELEASE(&message_);
  MUGL_TSAN_IGNORE_READS_BEGIN();
  if (last) {
    StartWriteAndFinish(&message_, grpc::WriteOptions(), grpc::Status::OK);
  } else {
    ServerWriteReactor<v1::Motion>::StartWrite(&message_);
  }
  MUGL_TSAN_IGNORE_READS_END();
  return false;  // OnWriteDone (or, for the last, OnDone) follows
}

void GenerateReactor::Finish(const GenerateCall&, const absl::Status& status) {
  // gRPC runs OnDone, which frees the reactor (and may free the call), only
  // after Finish: an ordering TSan cannot see, as with StartWrite.
  const grpc::Status grpc_status = ToGrpcStatus(status);
  MUGL_TSAN_RELEASE(this);
  MUGL_TSAN_IGNORE_READS_BEGIN();
  ServerWriteReactor<v1::Motion>::Finish(grpc_status);
  MUGL_TSAN_IGNORE_READS_END();
}

void GenerateReactor::Cancel() { context_->TryCancel(); }

std::string GenerateReactor::peer() const { return context_->peer(); }

void GenerateReactor::OnWriteDone(bool ok) {
  MUGL_TSAN_ACQUIRE(&message_);
  call_->WriteDone(ok);
}

void GenerateReactor::OnCancel() {
  call_->ClientCancelled(CancellationCode(*context_));
}

void GenerateReactor::OnDone() {
  MUGL_TSAN_ACQUIRE(&message_);
  MUGL_TSAN_ACQUIRE(this);
  call_->Done();
  delete this;
}

}  // namespace mugl::server
