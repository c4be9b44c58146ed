#include "server/generate_reactor.h"

#include <chrono>
#include <utility>

#include "absl/time/clock.h"
#include "server/generation_request.h"
#include "server/log.h"
#include "server/proto_conversion.h"
#include "server/status_util.h"
#include "server/tsan_annotations.h"

namespace mugl::server {
namespace {

absl::Time DeadlineOf(const grpc::CallbackServerContext& context) {
  const auto deadline = context.deadline();
  if (deadline == std::chrono::system_clock::time_point::max()) {
    return absl::InfiniteFuture();
  }
  return absl::FromChrono(deadline);
}

}  // namespace

grpc::ServerWriteReactor<v1::Motion>* GenerateReactor::Start(
    const GenerateDependencies& deps, grpc::CallbackServerContext* context,
    const v1::GenerateRequest& request) {
  auto reactor = std::make_shared<GenerateReactor>(deps, context);
  reactor->self_ = reactor;
  reactor->Begin(request);
  return reactor.get();
}

GenerateReactor::GenerateReactor(const GenerateDependencies& deps,
                                 grpc::CallbackServerContext* context)
    : deps_(deps), context_(context), started_at_(absl::Now()) {}

void GenerateReactor::Refuse(const absl::Status& status) {
  const grpc::Status refusal = ToGrpcStatus(status);
  {
    absl::MutexLock lock(&mu_);
    // Begin refuses before anything else reaches the call, in kStreaming,
    // where Refuse is always legal.
    state_.Refuse(refusal.error_code()).IgnoreError();
  }
  Finish(refusal);
}

void GenerateReactor::Begin(const v1::GenerateRequest& request) {
  if (!deps_.admission->TryAdmit()) {
    Refuse(absl::UnavailableError("the server is draining; retry elsewhere"));
    return;
  }
  admitted_ = true;
  absl::StatusOr<PreparedGeneration> prepared =
      PrepareGeneration(*deps_.registry, deps_.limits, request,
                        DeadlineOf(*context_), deps_.metrics);
  if (!prepared.ok()) {
    Refuse(prepared.status());
    return;
  }
  model_ = std::move(prepared->model);
  request_ = prepared->request;
  GenerationJobSpec job = std::move(prepared->job);
  job.sink = shared_from_this();
  // Hold mu_ across Enqueue so that a delivery racing with it sees job_.
  absl::ReleasableMutexLock lock(&mu_);
  state_.set_motion_count(request_.count);
  absl::StatusOr<JobId> id = deps_.scheduler->Enqueue(std::move(job));
  if (!id.ok()) {
    lock.Release();
    Refuse(id.status());
    return;
  }
  job_ = *id;
}

void GenerateReactor::OnMotions(std::vector<Motion> motions) {
  {
    absl::MutexLock lock(&mu_);
    if (!state_.AcceptsMotions()) return;  // cancelled or finished
    for (Motion& motion : motions) ready_.push_back(std::move(motion));
  }
  Pump();
}

void GenerateReactor::OnGenerationFailed(const absl::Status& status) {
  {
    absl::MutexLock lock(&mu_);
    if (!state_.RecordFailure(status).ok()) return;
    job_.reset();  // the scheduler has forgotten it
  }
  Pump();
}

void GenerateReactor::OnStalled(const absl::Status& status) {
  {
    absl::MutexLock lock(&mu_);
    // Refused once the call is cancelled or finished.
    if (!state_.StartCancelling(ToGrpcStatus(status).error_code()).ok()) {
      return;
    }
    job_.reset();  // the scheduler has forgotten it
    ready_.clear();
  }
  LogEvent(LogLevel::kWarning, "slow_client_cancelled",
           {{"peer", context_->peer()}, {"error", status.ToString()}});
  context_->TryCancel();
  {
    absl::MutexLock lock(&mu_);
    // Only this returns from kCancelling(Writing), so it is always legal.
    state_.TryCancelReturned().IgnoreError();
  }
  Pump();
}

void GenerateReactor::Pump() {
  absl::ReleasableMutexLock lock(&mu_);
  const GenerateCallState::Step step = state_.NextStep(!ready_.empty());
  switch (step.action) {
    case GenerateCallState::Step::Action::kWait:
      return;
    case GenerateCallState::Step::Action::kFinish:
      lock.Release();
      Finish(step.status);
      return;
    case GenerateCallState::Step::Action::kWrite: {
      Motion motion = std::move(ready_.front());
      ready_.pop_front();
      // After the last motion job_ stays: OnDone tells the scheduler the
      // call is over.
      lock.Release();
      Write(motion, step);
      return;
    }
  }
}

void GenerateReactor::Write(const Motion& motion,
                            const GenerateCallState::Step& step) {
  MotionToProto(motion, *model_, request_.viewpoint, request_.options,
                &message_);
  if (step.first_motion && deps_.metrics != nullptr) {
    deps_.metrics->RecordTimeToFirstMotion(absl::Now() - started_at_);
  }
  // gRPC serializes message_ in StartWrite and is done with it before
  // OnWriteDone or OnDone, after which the next Pump rewrites it or the
  // reactor is freed: an ordering TSan cannot see (tsan_annotations.h).
  MUGL_TSAN_RELEASE(&message_);
  MUGL_TSAN_IGNORE_READS_BEGIN();
  if (step.last_motion) {
    StartWriteAndFinish(&message_, grpc::WriteOptions(), step.status);
  } else {
    StartWrite(&message_);
  }
  MUGL_TSAN_IGNORE_READS_END();
}

void GenerateReactor::OnWriteDone(bool ok) {
  MUGL_TSAN_ACQUIRE(&message_);
  std::optional<JobId> consumed;
  {
    absl::MutexLock lock(&mu_);
    // A failed write means the stream is gone (client cancelled or left):
    // kCancelled. Refused (nothing changes) only with no write in flight,
    // which gRPC never reports: StartWriteAndFinish ends in OnDone alone.
    state_.WriteDone(ok).IgnoreError();
    if (ok) consumed = job_;
  }
  if (consumed.has_value()) deps_.scheduler->Consumed(*consumed, 1);
  if (!ok) CancelWork();
  Pump();
}

void GenerateReactor::CancelWork() {
  std::optional<JobId> job;
  {
    absl::MutexLock lock(&mu_);
    job = job_;
    job_.reset();
  }
  if (job.has_value()) deps_.scheduler->Cancel(*job);
}

void GenerateReactor::OnCancel() {
  {
    absl::MutexLock lock(&mu_);
    // Recorded unless the call already has its code (finished, or stalled:
    // RESOURCE_EXHAUSTED).
    state_.ClientCancelled(absl::Now() >= DeadlineOf(*context_)
                               ? grpc::StatusCode::DEADLINE_EXCEEDED
                               : grpc::StatusCode::CANCELLED);
  }
  CancelWork();
  {
    absl::MutexLock lock(&mu_);
    ready_.clear();
  }
  Pump();
}

void GenerateReactor::OnDone() {
  MUGL_TSAN_ACQUIRE(&message_);
  // The scheduler forgets the job (a finished call's last motion, or work a
  // cancelled one left), freeing its share of the queue limit.
  CancelWork();
  grpc::StatusCode code;
  {
    absl::MutexLock lock(&mu_);
    code = state_.final_code();
  }
  if (admitted_) deps_.admission->Release();
  if (deps_.metrics != nullptr) {
    deps_.metrics->RecordRequest(kGrpcProtocol, "mugl.v1.MotionGenerator",
                                 "Generate", GrpcCodeName(code),
                                 absl::Now() - started_at_);
  }
  // The scheduler may still hold a reference until its running batch is
  // delivered; the reactor is inert by now (kFinished).
  std::shared_ptr<GenerateReactor> self = std::move(self_);
}

}  // namespace mugl::server
