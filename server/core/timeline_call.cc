#include "server/core/timeline_call.h"

#include <atomic>
#include <memory>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "server/core/call_admission.h"
#include "server/core/call_record.h"
#include "server/core/task_pool.h"
#include "server/ops/log.h"

namespace mugl::server {

// One candidate request's sink: hands the scheduler's deliveries to the call
// with the request's position. Holds the call weakly: a call that is done
// may be gone while the scheduler still delivers a running batch.
class TimelineCall::CandidateSink final : public MotionSink {
 public:
  CandidateSink(std::weak_ptr<TimelineCall> call, int request)
      : call_(std::move(call)), request_(request) {}
  void OnMotions(std::vector<Motion> motions) override {
    if (auto call = call_.lock()) {
      call->OnCandidates(request_, std::move(motions));
    }
  }
  void OnGenerationFailed(const absl::Status& status) override {
    if (auto call = call_.lock()) call->OnCandidateFailure(status);
  }

 private:
  const std::weak_ptr<TimelineCall> call_;
  const int request_;
};

std::shared_ptr<TimelineCall> TimelineCall::Create(
    const ServingDependencies& deps, absl::string_view protocol,
    absl::string_view method, TimelineTransport* transport) {
  return std::make_shared<TimelineCall>(deps, protocol, method, transport);
}

TimelineCall::TimelineCall(const ServingDependencies& deps,
                           absl::string_view protocol, absl::string_view method,
                           TimelineTransport* transport)
    : deps_(deps),
      protocol_(protocol),
      method_(method),
      transport_(transport),
      started_at_(absl::Now()) {}

void TimelineCall::Refuse(const absl::Status& status) {
  {
    absl::MutexLock lock(&mu_);
    phase_ = Phase::kFinished;
    final_code_ = status.code();
  }
  transport_->Finish(*this, status);
}

void TimelineCall::Start(const v1::GenerateTimelineRequest& request,
                         absl::Time deadline) {
  if (!deps_.admission->TryAdmit()) {
    Refuse(CallAdmission::DrainingError());
    return;
  }
  admitted_ = true;
  absl::StatusOr<TimelineJob> job =
      PrepareTimeline(*deps_.registry, deps_.limits, request, deps_.metrics);
  if (!job.ok()) {
    Refuse(job.status());
    return;
  }
  const int queue_limit = deps_.scheduler->options().max_queued_motions;
  if (job->motion_cost > queue_limit) {
    Refuse(absl::InvalidArgumentError(absl::StrCat(
        "segments: the timeline needs ", job->motion_cost,
        " candidate motions, more than the server's queue holds at once (",
        queue_limit,
        ", --max_queued_motions); use fewer or shorter segments")));
    return;
  }
  job_ = *std::move(job);
  // One share group for all the call's jobs (never 0).
  static std::atomic<uint64_t> next_group{1};
  const uint64_t group = next_group.fetch_add(1);
  const std::shared_ptr<TimelineCall> self = shared_from_this();
  // Hold mu_ across the Enqueues so that deliveries racing with them wait.
  absl::ReleasableMutexLock lock(&mu_);
  phase_ = Phase::kGenerating;
  candidates_.resize(job_.plan.size());
  candidates_missing_ = job_.motion_cost;
  for (size_t i = 0; i < job_.plan.size(); ++i) {
    const CandidateRequest& planned = job_.plan[i];
    candidates_[i].reserve(planned.count);
    GenerationJobSpec spec;
    spec.model = job_.model;
    spec.request.class_id = planned.class_id;
    spec.request.count = planned.count;
    spec.request.seed = planned.seed;
    spec.request.viewpoint = job_.spec.viewpoint;
    spec.request.options = TimelineCandidateOptions();
    spec.deadline = deadline;
    spec.sink = std::make_shared<CandidateSink>(self, static_cast<int>(i));
    spec.flow_controlled = false;
    spec.share_group = group;
    absl::StatusOr<JobId> id = deps_.scheduler->Enqueue(std::move(spec));
    if (!id.ok()) {
      // All or none: what was queued is dropped.
      std::vector<JobId> queued = TakeJobsLocked();
      phase_ = Phase::kStarting;  // Refuse sets kFinished
      lock.Release();
      for (JobId queued_id : queued) deps_.scheduler->Cancel(queued_id);
      Refuse(id.status());
      return;
    }
    jobs_.push_back(*id);
  }
}

std::vector<JobId> TimelineCall::TakeJobsLocked() {
  std::vector<JobId> jobs;
  jobs.swap(jobs_);
  return jobs;
}

void TimelineCall::OnCandidates(int request, std::vector<Motion> motions) {
  bool complete = false;
  {
    absl::MutexLock lock(&mu_);
    if (phase_ != Phase::kGenerating) return;  // cancelled or failed
    for (Motion& motion : motions) {
      candidates_[request].push_back(std::move(motion));
    }
    candidates_missing_ -= static_cast<int64_t>(motions.size());
    if (candidates_missing_ <= 0) {
      phase_ = Phase::kComposing;
      jobs_.clear();  // every job is finished: the scheduler forgot them
      complete = true;
    }
  }
  if (!complete) return;
  auto self = shared_from_this();
  deps_.background->Post([self] { self->Compose(); });
}

void TimelineCall::OnCandidateFailure(const absl::Status& status) {
  FinishWith(status);
}

void TimelineCall::Compose() {
  std::vector<std::vector<Motion>> candidates;
  {
    absl::MutexLock lock(&mu_);
    if (phase_ != Phase::kComposing) return;  // cancelled meanwhile
    candidates.swap(candidates_);
  }
  absl::StatusOr<Timeline> timeline =
      ComposeTimeline(job_.spec, job_.model->generator->skeleton(),
                      job_.model->manifest().class_num_people, candidates);
  if (!timeline.ok()) {
    LogEvent(
        LogLevel::kError, "timeline_compose_failed",
        {{"protocol", protocol_}, {"error", timeline.status().ToString()}});
    FinishWith(absl::InternalError(absl::StrCat(
        "composing the timeline failed: ", timeline.status().message())));
    return;
  }
  {
    absl::MutexLock lock(&mu_);
    if (phase_ != Phase::kComposing) return;  // cancelled meanwhile
    phase_ = Phase::kDelivered;
  }
  transport_->Deliver(*this,
                      std::make_shared<const Timeline>(*std::move(timeline)));
}

void TimelineCall::FinishWith(const absl::Status& status) {
  std::vector<JobId> jobs;
  {
    absl::MutexLock lock(&mu_);
    if (phase_ == Phase::kDelivered || phase_ == Phase::kFinished) return;
    phase_ = Phase::kFinished;
    final_code_ = status.code();
    jobs = TakeJobsLocked();
    candidates_.clear();
  }
  for (JobId id : jobs) deps_.scheduler->Cancel(id);
  transport_->Finish(*this, status);
}

void TimelineCall::ClientCancelled(absl::StatusCode code) {
  FinishWith(absl::Status(code, code == absl::StatusCode::kDeadlineExceeded
                                    ? "the call's deadline passed"
                                    : "the client cancelled the call"));
}

void TimelineCall::Done(std::optional<absl::StatusCode> failed) {
  std::vector<JobId> jobs;
  absl::StatusCode code;
  {
    absl::MutexLock lock(&mu_);
    if (done_) return;
    done_ = true;
    if (failed.has_value()) final_code_ = *failed;
    code = final_code_;
    jobs = TakeJobsLocked();
    // After Done nothing is delivered or finished through the transport.
    if (phase_ != Phase::kDelivered) phase_ = Phase::kFinished;
  }
  for (JobId id : jobs) deps_.scheduler->Cancel(id);
  if (admitted_) deps_.admission->Release();
  RecordCall(deps_.metrics, protocol_, method_, code, started_at_);
}

}  // namespace mugl::server
