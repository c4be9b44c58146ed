#include "server/core/generate_call.h"

#include <algorithm>
#include <utility>

#include "absl/time/clock.h"
#include "server/core/call_record.h"
#include "server/core/generation_request.h"
#include "server/ops/log.h"

namespace mugl::server {

std::shared_ptr<GenerateCall> GenerateCall::Create(
    const ServingDependencies& deps, absl::string_view protocol,
    absl::string_view method, CallTransport* transport) {
  return std::make_shared<GenerateCall>(deps, protocol, method, transport);
}

GenerateCall::GenerateCall(const ServingDependencies& deps,
                           absl::string_view protocol, absl::string_view method,
                           CallTransport* transport)
    : deps_(deps),
      protocol_(protocol),
      method_(method),
      transport_(transport),
      started_at_(absl::Now()) {}

void GenerateCall::Refuse(const absl::Status& status) {
  {
    absl::MutexLock lock(&mu_);
    // Start refuses before anything else reaches the call, in kStreaming,
    // where Refuse is always legal.
    state_.Refuse(status.code()).IgnoreError();
  }
  transport_->Finish(*this, status);
}

void GenerateCall::Start(const v1::GenerateRequest& request,
                         absl::Time deadline, int motion_limit) {
  if (!deps_.admission->TryAdmit()) {
    Refuse(CallAdmission::DrainingError());
    return;
  }
  admitted_ = true;
  absl::StatusOr<GenerationJobSpec> job = PrepareGeneration(
      *deps_.registry, deps_.limits, request, deadline, deps_.metrics);
  if (!job.ok()) {
    Refuse(job.status());
    return;
  }
  if (motion_limit > 0) {
    job->request.count = std::min(job->request.count, motion_limit);
  }
  model_ = job->model;
  request_ = job->request;
  job->sink = shared_from_this();
  // Hold mu_ across Enqueue so that a delivery racing with it sees job_.
  absl::ReleasableMutexLock lock(&mu_);
  state_.set_motion_count(request_.count);
  absl::StatusOr<JobId> id = deps_.scheduler->Enqueue(*std::move(job));
  if (!id.ok()) {
    lock.Release();
    Refuse(id.status());
    return;
  }
  job_ = *id;
}

absl::StatusCode GenerateCall::final_code() const {
  absl::MutexLock lock(&mu_);
  return state_.final_code();
}

void GenerateCall::OnMotions(std::vector<Motion> motions) {
  {
    absl::MutexLock lock(&mu_);
    if (!state_.AcceptsMotions()) return;  // cancelled or finished
    for (Motion& motion : motions) ready_.push_back(std::move(motion));
  }
  Pump();
}

void GenerateCall::OnGenerationFailed(const absl::Status& status) {
  {
    absl::MutexLock lock(&mu_);
    if (!state_.RecordFailure(status).ok()) return;
    job_.reset();  // the scheduler has forgotten it
  }
  Pump();
}

void GenerateCall::OnStalled(const absl::Status& status) {
  {
    absl::MutexLock lock(&mu_);
    // Refused once the call is cancelled or finished.
    if (!state_.StartCancelling(status.code()).ok()) return;
    job_.reset();  // the scheduler has forgotten it
    ready_.clear();
  }
  LogEvent(LogLevel::kWarning, "slow_client_cancelled",
           {{"protocol", protocol_},
            {"peer", transport_->peer()},
            {"error", status.ToString()}});
  transport_->Cancel();
  {
    absl::MutexLock lock(&mu_);
    // Only this returns from kCancelling(Writing), so it is always legal.
    state_.TryCancelReturned().IgnoreError();
  }
  Pump();
}

void GenerateCall::DeadlinePassed() {
  std::optional<JobId> job;
  {
    absl::MutexLock lock(&mu_);
    if (!state_
             .RecordFailure(absl::DeadlineExceededError(
                 "the call's deadline passed before its motions were "
                 "generated"))
             .ok()) {
      return;  // finished, cancelled, or already failing
    }
    job = job_;
    job_.reset();
  }
  if (job.has_value()) deps_.scheduler->Cancel(*job);
  Pump();
}

void GenerateCall::Pump() {
  for (;;) {
    absl::ReleasableMutexLock lock(&mu_);
    const GenerateCallState::Step step = state_.NextStep(!ready_.empty());
    switch (step.action) {
      case GenerateCallState::Step::Action::kWait:
        return;
      case GenerateCallState::Step::Action::kFinish:
        lock.Release();
        transport_->Finish(*this, step.status);
        return;
      case GenerateCallState::Step::Action::kWrite: {
        Motion motion = std::move(ready_.front());
        ready_.pop_front();
        // After the last motion job_ stays: Done tells the scheduler the
        // call is over.
        lock.Release();
        if (step.first_motion && deps_.metrics != nullptr) {
          deps_.metrics->RecordTimeToFirstMotion(absl::Now() - started_at_);
        }
        if (!transport_->StartWrite(*this, motion, step.last_motion) ||
            step.last_motion) {
          return;  // WriteDone follows, or the call is over
        }
        // Written at once: as WriteDone(true), without recursion.
        std::optional<JobId> consumed;
        {
          absl::MutexLock relock(&mu_);
          state_.WriteDone(true).IgnoreError();  // kWriting: legal
          consumed = job_;
        }
        if (consumed.has_value()) deps_.scheduler->Consumed(*consumed, 1);
        break;
      }
    }
  }
}

void GenerateCall::WriteDone(bool ok) {
  std::optional<JobId> consumed;
  {
    absl::MutexLock lock(&mu_);
    // A failed write means the client is gone: kCancelled. Refused (nothing
    // changes) only with no write in flight, which transports never report.
    state_.WriteDone(ok).IgnoreError();
    if (ok) consumed = job_;
  }
  if (consumed.has_value()) deps_.scheduler->Consumed(*consumed, 1);
  if (!ok) CancelWork();
  Pump();
}

void GenerateCall::CancelWork() {
  std::optional<JobId> job;
  {
    absl::MutexLock lock(&mu_);
    job = job_;
    job_.reset();
  }
  if (job.has_value()) deps_.scheduler->Cancel(*job);
}

void GenerateCall::ClientCancelled(absl::StatusCode code) {
  {
    absl::MutexLock lock(&mu_);
    // Recorded unless the call already has its code (finished, or stalled:
    // RESOURCE_EXHAUSTED).
    state_.ClientCancelled(code);
    ready_.clear();
  }
  CancelWork();
  Pump();
}

void GenerateCall::Done(std::optional<absl::StatusCode> failed) {
  absl::StatusCode code;
  {
    absl::MutexLock lock(&mu_);
    if (done_) return;
    done_ = true;
    code = failed.value_or(state_.final_code());
    ready_.clear();
  }
  // The scheduler forgets the job (a finished call's last motion, or work a
  // cancelled one left), freeing its share of the queue limit.
  CancelWork();
  if (admitted_) deps_.admission->Release();
  RecordCall(deps_.metrics, protocol_, method_, code, started_at_);
}

}  // namespace mugl::server
