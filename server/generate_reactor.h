// One Generate call on the callback API: validates the request against the
// pinned model, queues its motions with the scheduler, and streams them back
// in index order as each batch finishes, with one write in flight (the next
// motion is written from OnWriteDone). Finishes when every motion is sent, on
// an error, or when the client cancels or its deadline passes (then its
// queued work is dropped). Flow control: each motion written counts as
// consumed with the scheduler, which generates at most a window ahead of the
// client and drops the call if the client stops reading (OnStalled).
//
// Where the call is lives in one GenerateCallState (generate_call_state.h has
// the states and every legal move). In short:
//
//   kStreaming <-> kWriting   one write in flight; OnWriteDone pumps the next
//       |                     motion
//       +--> kFinished        the last motion (StartWriteAndFinish), or a
//                             failure once the delivered motions are written
//   OnCancel, failed write:   -> kCancelled, or kCancelledWriting until the
//                             write in flight is done; then Finish
//   OnStalled:                -> kCancelling(Writing) while TryCancel runs
//                             (Finish waits), then as OnCancel; the call
//                             ends RESOURCE_EXHAUSTED
//
// Every event (a gRPC reaction or a scheduler delivery) updates the state
// under mu_ and then calls Pump, which asks the state for the next step
// (write a motion, finish with a status, or wait) and takes it outside mu_.
//
// Who may call it: the motion service creates one per call (Start) and hands
// it to gRPC. Thread-safe: gRPC callbacks and the scheduler's deliveries may
// arrive on different threads; the state they share is behind mu_. The object
// keeps itself alive until OnDone, and the scheduler's reference keeps it
// alive (inert) until its last batch is delivered.
#ifndef MUGL_SERVER_GENERATE_REACTOR_H_
#define MUGL_SERVER_GENERATE_REACTOR_H_

#include <grpcpp/grpcpp.h>

#include <deque>
#include <memory>
#include <optional>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "mugl/v1/motion.pb.h"
#include "server/call_admission.h"
#include "server/generate_call_state.h"
#include "server/loaded_model.h"
#include "server/metrics.h"
#include "server/model_registry.h"
#include "server/request_validation.h"
#include "server/scheduler.h"

namespace mugl::server {

// What every Generate call needs; owned by the server, outliving the calls.
struct GenerateDependencies {
  ModelRegistry* registry = nullptr;
  BatchScheduler* scheduler = nullptr;
  CallAdmission* admission = nullptr;
  ServerMetrics* metrics = nullptr;  // may be null
  RequestLimits limits;
};

class GenerateReactor final
    : public grpc::ServerWriteReactor<v1::Motion>,
      public MotionSink,
      public std::enable_shared_from_this<GenerateReactor> {
 public:
  // A reactor for the call, already queued or already finished with the
  // error that refused the request (UNAVAILABLE, INVALID_ARGUMENT,
  // RESOURCE_EXHAUSTED).
  static grpc::ServerWriteReactor<v1::Motion>* Start(
      const GenerateDependencies& deps, grpc::CallbackServerContext* context,
      const v1::GenerateRequest& request);

  // Use Start.
  GenerateReactor(const GenerateDependencies& deps,
                  grpc::CallbackServerContext* context);

  // MotionSink (the scheduler's delivery thread).
  void OnMotions(std::vector<Motion> motions) override;
  void OnGenerationFailed(const absl::Status& status) override;
  // The client read nothing for the stall timeout: the call is cancelled
  // (the client sees CANCELLED; the server records RESOURCE_EXHAUSTED).
  void OnStalled(const absl::Status& status) override;

  // grpc::ServerWriteReactor.
  void OnWriteDone(bool ok) override;
  void OnCancel() override;
  void OnDone() override;

 private:
  void Begin(const v1::GenerateRequest& request);
  // Finishes at once with `status` (before anything was queued).
  void Refuse(const absl::Status& status);
  // Takes the state's next step: the next write, the final Finish, or
  // nothing (something is in flight).
  void Pump();
  // Converts and starts writing `motion` (StartWriteAndFinish for the last).
  void Write(const Motion& motion, const GenerateCallState::Step& step);
  void CancelWork();

  const GenerateDependencies deps_;
  grpc::CallbackServerContext* const context_;
  const absl::Time started_at_;
  bool admitted_ = false;  // set in Begin, read in OnDone

  // Written by Begin before any other thread sees the reactor.
  std::shared_ptr<const LoadedModel> model_;
  ValidatedGenerateRequest request_;
  std::shared_ptr<GenerateReactor> self_;  // released in OnDone

  absl::Mutex mu_;
  std::optional<JobId> job_ ABSL_GUARDED_BY(mu_);
  std::deque<Motion> ready_ ABSL_GUARDED_BY(mu_);  // delivered, not yet sent
  // Streaming, writing, cancelling (TryCancel running: Finish, and so
  // OnDone, after which the context is gone, must wait), cancelled or
  // finished; the final code and a pending failure.
  GenerateCallState state_ ABSL_GUARDED_BY(mu_);

  // The message being written; touched only by the one writer at a time
  // (a writing state passes it from Pump to OnWriteDone).
  v1::Motion message_;
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_GENERATE_REACTOR_H_
