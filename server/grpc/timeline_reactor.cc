#include "server/grpc/timeline_reactor.h"

#include <utility>

#include "absl/time/clock.h"
#include "server/core/call_record.h"
#include "server/core/timeline_parts.h"
#include "server/core/tsan_annotations.h"
#include "server/grpc/call_deadline.h"
#include "server/grpc/status_util.h"

namespace mugl::server {

grpc::ServerWriteReactor<v1::TimelinePart>* TimelineReactor::Start(
    const ServingDependencies& deps, grpc::CallbackServerContext* context,
    const v1::GenerateTimelineRequest& request) {
  auto* reactor = new TimelineReactor(deps, context);  // freed by OnDone
  reactor->call_->Start(request, CallDeadline(*context));
  return reactor;
}

TimelineReactor::TimelineReactor(const ServingDependencies& deps,
                                 grpc::CallbackServerContext* context)
    : context_(context),
      call_(TimelineCall::Create(deps, kGrpcProtocol, "GenerateTimeline",
                                 this)) {}

void TimelineReactor::Deliver(const TimelineCall& call,
                              std::shared_ptr<const Timeline> timeline) {
  parts_ = TimelineToParts(*timeline, call.job(), kTimelinePartFrames);
  WriteNext();
}

void TimelineReactor::WriteNext() {
  size_t index;
  {
    absl::MutexLock lock(&mu_);
    index = next_++;
  }
  v1::TimelinePart* part = &parts_[index];
  // gRPC is done with the part before OnWriteDone / OnDone (see
  // generate_reactor.cc): an ordering TSan cannot see.
  MUGL_TSAN_RELEASE(part);
  MUGL_TSAN_IGNORE_READS_BEGIN();
  if (index + 1 == parts_.size()) {
    StartWriteAndFinish(part, grpc::WriteOptions(), grpc::Status::OK);
  } else {
    StartWrite(part);
  }
  MUGL_TSAN_IGNORE_READS_END();
}

void TimelineReactor::Finish(const TimelineCall&, const absl::Status& status) {
  FinishWith(ToGrpcStatus(status));
}

void TimelineReactor::FinishWith(const grpc::Status& status) {
  // gRPC runs OnDone, which frees the reactor, only after Finish: an
  // ordering TSan cannot see (generate_reactor.cc).
  MUGL_TSAN_RELEASE(this);
  MUGL_TSAN_IGNORE_READS_BEGIN();
  ServerWriteReactor<v1::TimelinePart>::Finish(status);
  MUGL_TSAN_IGNORE_READS_END();
}

void TimelineReactor::OnWriteDone(bool ok) {
  // Only writes before the last report here (the last one finishes the
  // call); a failed one means the client is gone: gRPC cancels the call.
  if (!ok) {
    FinishWith(
        grpc::Status(grpc::StatusCode::CANCELLED, "the client went away"));
    return;
  }
  WriteNext();
}

void TimelineReactor::OnCancel() {
  call_->ClientCancelled(CancellationCode(*context_));
}

void TimelineReactor::OnDone() {
  MUGL_TSAN_ACQUIRE(this);
  {
    absl::MutexLock lock(&mu_);
    for (v1::TimelinePart& part : parts_) MUGL_TSAN_ACQUIRE(&part);
  }
  call_->Done(context_->IsCancelled() ? std::optional<absl::StatusCode>(
                                            absl::StatusCode::kCancelled)
                                      : std::nullopt);
  delete this;
}

}  // namespace mugl::server
