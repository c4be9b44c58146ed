// One GenerateTimeline call's life, the same for both edges: admit (or refuse
// while draining), pin the model and validate the segments
// (timeline_request.h), refuse a timeline whose candidates could never fit
// the queue, queue every candidate request with the batcher (all or none:
// their motions count against --max_queued_motions like any call's), collect
// the candidates, compose the timeline on the background pool
// (motion/timeline/timeline_compose.h), and hand it to the edge's
// TimelineTransport; cancel the queued work when the client leaves or its
// deadline passes; when the transport is done, release the admission and
// record the call.
//
//   Start --refused--> transport.Finish(error) ................. Done
//     |
//     +--> candidates (one job per planned request) --> compose
//          --> transport.Deliver(timeline) ...................... Done
//          a failure, cancel or deadline --> transport.Finish(status) --> Done
//
// The edges: grpc/timeline_reactor.h (the timeline in TimelinePart messages,
// one write in flight), http/http_timeline.h (one JSON document, or an
// export file).
//
// Who may call it: the edges. Thread-safe: transport reports, scheduler
// deliveries and the compose task may arrive on different threads. Exactly
// one of Deliver and Finish is called, outside the call's lock; the transport
// must stay valid until it has called Done, after which the call never
// touches it.
#ifndef MUGL_SERVER_CORE_TIMELINE_CALL_H_
#define MUGL_SERVER_CORE_TIMELINE_CALL_H_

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
#include "motion/timeline/timeline_compose.h"
#include "mugl/v1/motion.pb.h"
#include "server/batching/generation_job.h"
#include "server/core/serving_dependencies.h"
#include "server/core/timeline_request.h"

namespace mugl::server {

class TimelineCall;

// An edge's side of a timeline call.
class TimelineTransport {
 public:
  virtual ~TimelineTransport() = default;
  // The timeline is ready: send it (call.job() says how it was asked for).
  // The transport calls Done when it is through.
  virtual void Deliver(const TimelineCall& call,
                       std::shared_ptr<const Timeline> timeline) = 0;
  // End the call with `status` (a refusal, a failure, a cancellation);
  // nothing was delivered. The transport calls Done when it is through.
  virtual void Finish(const TimelineCall& call, const absl::Status& status) = 0;
};

class TimelineCall final : public std::enable_shared_from_this<TimelineCall> {
 public:
  // `protocol` labels the metrics (kGrpcProtocol, kHttpProtocol), `method`
  // names the call ("GenerateTimeline").
  static std::shared_ptr<TimelineCall> Create(const ServingDependencies& deps,
                                              absl::string_view protocol,
                                              absl::string_view method,
                                              TimelineTransport* transport);

  // Admits, validates and queues the candidates; work still queued at
  // `deadline` is dropped (the call then finishes DEADLINE_EXCEEDED). A
  // refused call is finished at once through the transport. Call once.
  void Start(const v1::GenerateTimelineRequest& request, absl::Time deadline);

  // The client left or its deadline passed (`code` CANCELLED or
  // DEADLINE_EXCEEDED): the queued work is dropped; unless the timeline was
  // already delivered, the call finishes with `code`.
  void ClientCancelled(absl::StatusCode code);
  // The transport is through (after Finish, or after sending what Deliver
  // gave it): drops what the batcher still holds, releases the admission
  // and records the call with its final code, or with `failed` when the
  // transport could not send the delivered timeline. Once.
  void Done(std::optional<absl::StatusCode> failed = std::nullopt);

  // Set by a successful Start (before Deliver).
  const TimelineJob& job() const { return job_; }

  // Use Create.
  TimelineCall(const ServingDependencies& deps, absl::string_view protocol,
               absl::string_view method, TimelineTransport* transport);

 private:
  class CandidateSink;
  enum class Phase {
    kStarting,    // before Start queued anything
    kGenerating,  // candidate jobs outstanding
    kComposing,   // the compose task runs
    kDelivered,   // Deliver called
    kFinished,    // Finish called (or about to be)
  };

  void Refuse(const absl::Status& status);
  // A candidate job delivered motions / failed (the scheduler's delivery
  // thread).
  void OnCandidates(int request, std::vector<Motion> motions);
  void OnCandidateFailure(const absl::Status& status);
  // Runs on the background pool.
  void Compose();
  // Ends the call with `status` unless it already ended; cancels the jobs.
  void FinishWith(const absl::Status& status);
  std::vector<JobId> TakeJobsLocked() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);

  const ServingDependencies deps_;
  const std::string protocol_;
  const std::string method_;
  TimelineTransport* const transport_;
  const absl::Time started_at_;
  bool admitted_ = false;  // set in Start, read in Done
  // Written by Start before any job is queued; read-only afterwards.
  TimelineJob job_;

  mutable absl::Mutex mu_;
  Phase phase_ ABSL_GUARDED_BY(mu_) = Phase::kStarting;
  std::vector<JobId> jobs_ ABSL_GUARDED_BY(mu_);
  // Per planned request: its motions so far.
  std::vector<std::vector<Motion>> candidates_ ABSL_GUARDED_BY(mu_);
  int64_t candidates_missing_ ABSL_GUARDED_BY(mu_) = 0;
  absl::StatusCode final_code_ ABSL_GUARDED_BY(mu_) = absl::StatusCode::kOk;
  bool done_ ABSL_GUARDED_BY(mu_) = false;
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_CORE_TIMELINE_CALL_H_
