// One Generate call's life, the same for both edges: admit (or refuse while
// draining), pin the model version and validate (generation_request.h),
// queue the motions with the batcher (flow-controlled), hand them in index
// order to the edge's CallTransport with one write in flight, cancel the
// queued work when the client leaves, stalls or its deadline passes, and,
// when the transport is done, release the admission and record the call.
//
//   Start --refused--> transport.Finish(error) ............. Done
//     |
//     +--> OnMotions -> StartWrite -> WriteDone -> StartWrite ... -> the last
//          StartWrite (which ends the call OK) ................ Done
//          a failure, cancel or stall -> transport.Finish(status) -> Done
//
// Where the call is lives in one GenerateCallState (generate_call_state.h:
// its states and every legal move). Every event (a transport's report or a
// scheduler delivery) updates it under mu_, then Pump asks it for the next
// step (write a motion, finish, or wait) and takes it outside mu_.
//
// An edge implements CallTransport: the gRPC reactor (grpc/generate_reactor.h)
// with StartWrite / StartWriteAndFinish / Finish / TryCancel, the HTTP
// stream (http/http_generate_stream.h) with frames on its connection, the
// HTTP export (http/http_export.cc) by collecting the motions.
//
// Who may call it: the edges. Thread-safe: transport reports and scheduler
// deliveries may arrive on different threads. The transport must stay valid
// until it has called Done; after Done the call never touches it (the
// scheduler may keep the call, inert, until its running batch is delivered).
#ifndef MUGL_SERVER_CORE_GENERATE_CALL_H_
#define MUGL_SERVER_CORE_GENERATE_CALL_H_

#include <deque>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "motion/motion.h"
#include "mugl/v1/motion.pb.h"
#include "server/batching/generation_job.h"
#include "server/core/generate_call_state.h"
#include "server/core/serving_dependencies.h"
#include "server/models/loaded_model.h"

namespace mugl::server {

class GenerateCall;

// An edge's side of a Generate call. The call makes every request on it
// outside its own lock, at most one write in flight.
class CallTransport {
 public:
  virtual ~CallTransport() = default;
  // Start sending `motion` (call.model() and call.request() say how it is
  // converted). `last`: the call's last motion; its write also ends the call
  // with OK, and no WriteDone follows (the transport calls Done when it is
  // through). Otherwise returns true if the write already completed
  // successfully (the call goes on at once, no WriteDone follows), false if
  // WriteDone(ok) will follow.
  virtual bool StartWrite(const GenerateCall& call, const Motion& motion,
                          bool last) = 0;
  // End the call with `status` (not OK: a refusal, a failure, a
  // cancellation); no write is in flight. The transport calls Done when it
  // is through.
  virtual void Finish(const GenerateCall& call, const absl::Status& status) = 0;
  // The client stalled: cancel the transport's call now (gRPC's TryCancel,
  // closing the HTTP connection). May report ClientCancelled or WriteDone
  // from inside; Finish follows once it returns.
  virtual void Cancel() = 0;
  // The client's address, for log lines.
  virtual std::string peer() const = 0;
};

class GenerateCall final : public MotionSink,
                           public std::enable_shared_from_this<GenerateCall> {
 public:
  // `protocol` labels the call's metrics (kGrpcProtocol, kHttpProtocol),
  // `method` names it ("Generate", "Export").
  static std::shared_ptr<GenerateCall> Create(const ServingDependencies& deps,
                                              absl::string_view protocol,
                                              absl::string_view method,
                                              CallTransport* transport);

  // Admits the call, pins its model version, validates the request and
  // queues its motions, work still queued at `deadline` being dropped. With
  // `motion_limit` > 0, only the first motion_limit motions of the request
  // are generated (motion i of a request does not depend on its count). A
  // refused call (UNAVAILABLE while draining or with no model, NOT_FOUND,
  // INVALID_ARGUMENT, RESOURCE_EXHAUSTED when the queue is full) is finished
  // at once through the transport's Finish. Call once.
  void Start(const v1::GenerateRequest& request, absl::Time deadline,
             int motion_limit = 0);

  // The transport's reports.
  // The write StartWrite began completed; !ok: the client is gone.
  void WriteDone(bool ok);
  // The client left or its deadline passed (`code` DEADLINE_EXCEEDED or
  // CANCELLED): the queued work is dropped and the call finishes.
  void ClientCancelled(absl::StatusCode code);
  // The deadline passed on an edge whose transport has no deadline of its
  // own (HTTP): the motions already delivered are still sent, then the call
  // ends DEADLINE_EXCEEDED; what is queued or being generated is dropped.
  void DeadlinePassed();
  // The transport is through with the call (after Finish, or after the last
  // motion's write): drops what the batcher still holds, releases the
  // admission and records the call with its final code, or with `failed`
  // when the transport failed after the call (an export it could not
  // render). Once; later calls do nothing.
  void Done(std::optional<absl::StatusCode> failed = std::nullopt);

  // Set by a successful Start (before the first StartWrite).
  const LoadedModel& model() const { return *model_; }
  const GenerationRequest& request() const { return request_; }
  // The code the call ends (or ended) with; OK until one is recorded.
  absl::StatusCode final_code() const;

  // MotionSink (the scheduler's delivery thread).
  void OnMotions(std::vector<Motion> motions) override;
  void OnGenerationFailed(const absl::Status& status) override;
  // The client read nothing for the stall timeout: the transport is
  // cancelled (the call ends RESOURCE_EXHAUSTED).
  void OnStalled(const absl::Status& status) override;

  // Use Create.
  GenerateCall(const ServingDependencies& deps, absl::string_view protocol,
               absl::string_view method, CallTransport* transport);

 private:
  // Refuses the call (before anything was queued) with `status`.
  void Refuse(const absl::Status& status);
  // Takes the state's next steps until one is left in flight (a write, the
  // Finish) or there is nothing to do.
  void Pump();
  // Tells the scheduler to forget the job, if it still has one.
  void CancelWork();

  const ServingDependencies deps_;
  const std::string protocol_;
  const std::string method_;
  CallTransport* const transport_;
  const absl::Time started_at_;

  // Written by Start before another thread sees the call.
  bool admitted_ = false;
  std::shared_ptr<const LoadedModel> model_;
  GenerationRequest request_;

  mutable absl::Mutex mu_;
  std::optional<JobId> job_ ABSL_GUARDED_BY(mu_);
  std::deque<Motion> ready_ ABSL_GUARDED_BY(mu_);  // delivered, not yet sent
  GenerateCallState state_ ABSL_GUARDED_BY(mu_);
  bool done_ ABSL_GUARDED_BY(mu_) = false;
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_CORE_GENERATE_CALL_H_
