#include "client/loadgen/load_runner.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/time/clock.h"
#include "client/loadgen/grpc_transport.h"

namespace mugl::loadgen {

LoadRunner::LoadRunner(
    const LoadOptions& options,
    std::vector<std::vector<std::shared_ptr<grpc::Channel>>> channels,
    const RequestPlan& plan, int64_t first_number)
    : LoadRunner(options, std::make_shared<GrpcTransport>(channels), plan,
                 first_number) {}

LoadRunner::LoadRunner(const LoadOptions& options,
                       std::shared_ptr<CallTransport> transport,
                       const RequestPlan& plan, int64_t first_number)
    : options_(options),
      plan_(plan),
      first_number_(first_number),
      num_targets_(static_cast<int>(options.targets.size())),
      transport_(std::move(transport)) {
  for (const std::string& name : options_.retry_codes) {
    absl::StatusOr<grpc::StatusCode> code = ParseRetryCode(name);
    if (code.ok()) retry_codes_.push_back(*code);
  }
}

v1::GenerateRequest LoadRunner::MakeRequest(const RequestRecord& record) const {
  const PlannedRequest& planned = record.plan;
  v1::GenerateRequest request;
  request.set_class_id(planned.class_id);
  request.set_count(planned.count);
  request.set_seed(planned.seed);
  request.set_viewpoint(planned.viewpoint);
  request.set_frame(options_.y_up ? v1::COORDINATE_FRAME_Y_UP_CENTERED
                                  : v1::COORDINATE_FRAME_CAMERA);
  request.set_upsample(options_.upsample);
  request.set_include_rotations(options_.rotations);
  if (record.selector >= 0) {
    request.set_model(options_.model);
    request.set_model_version(SelectorOfRequest(options_, planned.number));
  }
  return request;
}

bool LoadRunner::ClaimNextLocked(absl::Time now, int64_t* number) {
  if (starting_done_) return false;
  if ((options_.requests > 0 && next_number_ >= options_.requests) ||
      now >= end_of_starts_) {
    starting_done_ = true;
    return false;
  }
  *number = first_number_ + next_number_++;
  return true;
}

void LoadRunner::StartRequest(int64_t number, absl::Time scheduled) {
  auto owned = std::make_unique<RequestRecord>(plan_.Get(number), scheduled);
  RequestRecord* record = owned.get();
  record->selector = SelectorIndexOfRequest(options_, number);
  {
    absl::MutexLock lock(&mu_);
    records_.push_back(std::move(owned));
  }
  const int target = static_cast<int>(
      round_robin_.fetch_add(1, std::memory_order_relaxed) % num_targets_);
  StartAttempt(record, target);
}

void LoadRunner::StartAttempt(RequestRecord* record, int target) {
  record->BeginAttempt(target);
  // Consecutive attempts of one target spread over its connections.
  const int64_t connection =
      record->plan.number +
      static_cast<int64_t>(record->attempt_targets.size());
  transport_->StartAttempt(
      target, connection, MakeRequest(*record),
      absl::Microseconds(std::llround(options_.deadline_seconds * 1e6)), record,
      [this](RequestRecord* r, const grpc::Status& status) {
        OnAttemptDone(r, status);
      });
}

void LoadRunner::OnAttemptDone(RequestRecord* record,
                               const grpc::Status& status) {
  record->EndAttempt(status);
  const absl::Time now = absl::Now();
  const int attempts = static_cast<int>(record->attempt_targets.size());
  const bool retryable = std::find(retry_codes_.begin(), retry_codes_.end(),
                                   status.error_code()) != retry_codes_.end();
  if (retryable && attempts <= options_.retries) {
    double factor;
    {
      absl::MutexLock lock(&mu_);
      factor = absl::Uniform(jitter_, 0.5, 1.0);
    }
    const double backoff_ms =
        std::min(options_.backoff_max_ms,
                 options_.backoff_initial_ms * std::ldexp(1.0, attempts - 1)) *
        factor;
    const int next = (record->attempt_targets.back() + 1) % num_targets_;
    timers_.Schedule(now + absl::Microseconds(std::llround(backoff_ms * 1e3)),
                     [this, record, next] { StartAttempt(record, next); });
    return;
  }
  record->Finish(now);
  int64_t number = 0;
  bool start_next = false;
  {
    absl::MutexLock lock(&mu_);
    last_finish_ = std::max(last_finish_, now);
    if (options_.concurrency > 0 && ClaimNextLocked(now, &number)) {
      start_next = true;  // in_flight_ stays
    } else {
      --in_flight_;
    }
  }
  if (start_next) StartRequest(number, now);
}

LoadResult LoadRunner::Run(absl::Duration duration) {
  if (duration <= absl::ZeroDuration()) {
    duration =
        options_.duration_seconds > 0
            ? absl::Microseconds(std::llround(options_.duration_seconds * 1e6))
            : absl::InfiniteDuration();
  }
  const absl::Time start = absl::Now();
  const absl::Time end_of_starts = start + duration;
  int64_t skipped = 0;
  {
    absl::MutexLock lock(&mu_);
    end_of_starts_ = end_of_starts;
    last_finish_ = start;
  }
  if (options_.concurrency > 0) {
    std::vector<int64_t> numbers;
    {
      absl::MutexLock lock(&mu_);
      int64_t number = 0;
      for (int i = 0; i < options_.concurrency; ++i) {
        if (!ClaimNextLocked(start, &number)) break;
        numbers.push_back(number);
      }
      in_flight_ += static_cast<int64_t>(numbers.size());
      if (numbers.empty()) starting_done_ = true;
    }
    for (int64_t number : numbers) StartRequest(number, start);
  } else {
    const absl::Duration interval = absl::Seconds(1.0 / options_.rate);
    for (int64_t i = 0;; ++i) {
      const absl::Time scheduled = start + i * interval;
      if (scheduled >= end_of_starts ||
          (options_.requests > 0 && i >= options_.requests)) {
        break;
      }
      const absl::Duration wait = scheduled - absl::Now();
      if (wait > absl::ZeroDuration()) absl::SleepFor(wait);
      {
        absl::MutexLock lock(&mu_);
        if (in_flight_ >= options_.max_in_flight) {
          ++skipped;
          continue;
        }
        ++in_flight_;
        ++next_number_;
      }
      StartRequest(first_number_ + i, scheduled);
    }
    absl::MutexLock lock(&mu_);
    starting_done_ = true;
  }

  LoadResult result;
  absl::MutexLock lock(&mu_);
  mu_.Await(absl::Condition(
      +[](LoadRunner* runner) ABSL_EXCLUSIVE_LOCKS_REQUIRED(runner->mu_) {
        return runner->starting_done_ && runner->in_flight_ == 0;
      },
      this));
  result.start = start;
  result.end = last_finish_;
  result.records = std::move(records_);
  result.skipped = skipped;
  return result;
}

}  // namespace mugl::loadgen
