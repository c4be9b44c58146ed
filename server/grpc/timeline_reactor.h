// One GenerateTimeline call on gRPC's callback API: the gRPC transport of a
// core/timeline_call.h TimelineCall, which owns the call's life. The reactor
// only translates: the delivered timeline into TimelinePart messages
// (core/timeline_parts.h) written one at a time (StartWriteAndFinish for the
// last), the core's Finish into Finish(grpc::Status), and gRPC's OnCancel and
// OnDone into the call's ClientCancelled and Done.
//
// Who may call it: the motion service creates one per call (Start) and hands
// it to gRPC. Thread-safe: gRPC callbacks and the compose task arrive on
// different threads; writes are serialised by having one in flight. The
// reactor keeps itself alive until OnDone.
#ifndef MUGL_SERVER_GRPC_TIMELINE_REACTOR_H_
#define MUGL_SERVER_GRPC_TIMELINE_REACTOR_H_

#include <grpcpp/grpcpp.h>

#include <memory>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"
#include "mugl/v1/motion.grpc.pb.h"
#include "server/core/serving_dependencies.h"
#include "server/core/timeline_call.h"

namespace mugl::server {

class TimelineReactor final : public grpc::ServerWriteReactor<v1::TimelinePart>,
                              public TimelineTransport {
 public:
  static grpc::ServerWriteReactor<v1::TimelinePart>* Start(
      const ServingDependencies& deps, grpc::CallbackServerContext* context,
      const v1::GenerateTimelineRequest& request);

  // TimelineTransport (outside the call's lock).
  void Deliver(const TimelineCall& call,
               std::shared_ptr<const Timeline> timeline) override;
  void Finish(const TimelineCall& call, const absl::Status& status) override;

  // grpc::ServerWriteReactor.
  void OnWriteDone(bool ok) override;
  void OnCancel() override;
  void OnDone() override;

 private:
  TimelineReactor(const ServingDependencies& deps,
                  grpc::CallbackServerContext* context);
  // Starts writing parts_[next_]; the last one also finishes the call.
  void WriteNext() ABSL_LOCKS_EXCLUDED(mu_);
  // Finishes the call with `status` (OnDone follows).
  void FinishWith(const grpc::Status& status);

  grpc::CallbackServerContext* const context_;
  const std::shared_ptr<TimelineCall> call_;
  absl::Mutex mu_;
  // Filled once by Deliver before the first write; each part is touched by
  // the one write in flight (StartWrite .. OnWriteDone).
  std::vector<v1::TimelinePart> parts_;
  size_t next_ ABSL_GUARDED_BY(mu_) = 0;
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_GRPC_TIMELINE_REACTOR_H_
