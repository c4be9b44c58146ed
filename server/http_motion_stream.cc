#include "server/http_motion_stream.h"

#include <utility>

#include "absl/time/clock.h"
#include "server/generation_request.h"
#include "server/health_state.h"
#include "server/metrics.h"
#include "server/status_util.h"

namespace mugl::server {
namespace {

void RecordCall(const GenerateDependencies& deps, absl::string_view method,
                absl::StatusCode code, absl::Time started_at) {
  if (deps.metrics == nullptr) return;
  deps.metrics->RecordRequest(kHttpProtocol, kMotionServiceName, method,
                              GrpcCodeName(static_cast<grpc::StatusCode>(code)),
                              absl::Now() - started_at);
}

}  // namespace

absl::StatusOr<std::shared_ptr<HttpMotionStream>> HttpMotionStream::Start(
    const GenerateDependencies& deps, const v1::GenerateRequest& request,
    absl::Time deadline, absl::string_view method) {
  const absl::Time started_at = absl::Now();
  if (!deps.admission->TryAdmit()) {
    RecordCall(deps, method, absl::StatusCode::kUnavailable, started_at);
    return absl::UnavailableError("the server is draining; retry elsewhere");
  }
  auto stream = std::make_shared<HttpMotionStream>(deps, method, started_at);
  absl::StatusOr<PreparedGeneration> prepared = PrepareGeneration(
      *deps.registry, deps.limits, request, deadline, deps.metrics);
  if (!prepared.ok()) {
    stream->Close(prepared.status().code());
    return prepared.status();
  }
  stream->deadline_ = deadline;
  stream->model_ = std::move(prepared->model);
  stream->request_ = prepared->request;
  GenerationJobSpec job = std::move(prepared->job);
  job.sink = stream;
  absl::StatusOr<JobId> id;
  {
    // Held across Enqueue so that a delivery racing with it sees job_.
    absl::MutexLock lock(&stream->mu_);
    id = deps.scheduler->Enqueue(std::move(job));
    if (id.ok()) stream->job_ = *id;
  }
  if (!id.ok()) {
    stream->Close(id.status().code());
    return id.status();
  }
  return stream;
}

HttpMotionStream::HttpMotionStream(const GenerateDependencies& deps,
                                   absl::string_view method,
                                   absl::Time started_at)
    : deps_(deps), method_(method), started_at_(started_at) {}

HttpMotionStream::~HttpMotionStream() {
  // Every path closes the stream; this only guards a handler that forgot.
  Close(absl::StatusCode::kCancelled);
}

HttpMotionStream::Event HttpMotionStream::Next() {
  Event event;
  if (returned_ == request_.count) return event;  // kEnd
  absl::MutexLock lock(&mu_);
  auto has_news = [this]() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) {
    return !ready_.empty() || failure_.has_value();
  };
  mu_.AwaitWithDeadline(absl::Condition(&has_news), deadline_);
  if (!ready_.empty()) {
    event.kind = Event::Kind::kMotion;
    event.motion = std::move(ready_.front());
    ready_.pop_front();
    ++returned_;
    event.last = returned_ == request_.count;
    if (!first_motion_sent_ && deps_.metrics != nullptr) {
      deps_.metrics->RecordTimeToFirstMotion(absl::Now() - started_at_);
    }
    first_motion_sent_ = true;
    return event;
  }
  event.kind = Event::Kind::kFailure;
  event.status = failure_.has_value()
                     ? *failure_
                     : absl::DeadlineExceededError(
                           "the call's deadline passed before its motions "
                           "were generated");
  return event;
}

void HttpMotionStream::Consumed() {
  std::optional<JobId> job;
  {
    absl::MutexLock lock(&mu_);
    job = job_;
  }
  if (job.has_value()) deps_.scheduler->Consumed(*job, 1);
}

void HttpMotionStream::Close(absl::StatusCode code) {
  std::optional<JobId> job;
  {
    absl::MutexLock lock(&mu_);
    if (closed_) return;
    closed_ = true;
    job = job_;
    job_.reset();
    ready_.clear();
  }
  if (job.has_value()) deps_.scheduler->Cancel(*job);
  deps_.admission->Release();
  RecordCall(deps_, method_, code, started_at_);
}

void HttpMotionStream::OnMotions(std::vector<Motion> motions) {
  absl::MutexLock lock(&mu_);
  if (closed_ || failure_.has_value()) return;
  for (Motion& motion : motions) ready_.push_back(std::move(motion));
}

void HttpMotionStream::OnGenerationFailed(const absl::Status& status) {
  absl::MutexLock lock(&mu_);
  job_.reset();  // the scheduler has forgotten it
  if (!failure_.has_value()) failure_ = status;
}

void HttpMotionStream::OnStalled(const absl::Status& status) {
  absl::MutexLock lock(&mu_);
  job_.reset();  // the scheduler has forgotten it
  ready_.clear();
  if (!failure_.has_value()) failure_ = status;
}

}  // namespace mugl::server
