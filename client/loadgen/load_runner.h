// Drives one load run: starts Generate calls by the plan (closed loop: a
// fixed number in flight; open loop: at a fixed rate), sends them round
// robin over the targets through a CallTransport (gRPC's callback API, or
// HTTP/1.1 worker threads), retries UNAVAILABLE ones on the next target
// after a backoff (LoadOptions), and keeps a RequestRecord per request.
//
// Who may call it: mugl_loadgen_main.cc and tests. Run() blocks its caller
// (which paces open-loop arrivals) until every request has finished; the
// state the transport's threads share is behind mu_.
#ifndef MUGL_CLIENT_LOADGEN_LOAD_RUNNER_H_
#define MUGL_CLIENT_LOADGEN_LOAD_RUNNER_H_

#include <grpcpp/grpcpp.h>

#include <atomic>
#include <cstdint>
#include <deque>
#include <memory>
#include <vector>

#include "absl/base/thread_annotations.h"
#include "absl/random/random.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "client/loadgen/call_transport.h"
#include "client/loadgen/load_options.h"
#include "client/loadgen/request_plan.h"
#include "client/loadgen/request_record.h"
#include "client/loadgen/timer_queue.h"
#include "mugl/v1/motion.grpc.pb.h"

namespace mugl::loadgen {

// Everything a run observed.
struct LoadResult {
  absl::Time start;
  absl::Time end;  // when the last request finished
  // Every request started, in start order.
  std::deque<std::unique_ptr<RequestRecord>> records;
  // Open loop: arrivals not sent because max_in_flight were in flight.
  int64_t skipped = 0;
};

class LoadRunner {
 public:
  // `transport` reaches options.targets (it may be shared with another
  // runner, e.g. a warm-up's, one run at a time). Request numbers start at
  // `first_number` (a warm-up phase uses other numbers than the run).
  LoadRunner(const LoadOptions& options,
             std::shared_ptr<CallTransport> transport, const RequestPlan& plan,
             int64_t first_number = 0);
  // gRPC: `channels[t]` serve `options.targets[t]`; each holds
  // options.connections_per_target channels.
  LoadRunner(const LoadOptions& options,
             std::vector<std::vector<std::shared_ptr<grpc::Channel>>> channels,
             const RequestPlan& plan, int64_t first_number = 0);
  LoadRunner(const LoadRunner&) = delete;
  LoadRunner& operator=(const LoadRunner&) = delete;

  // Runs for options.duration_seconds (or `duration` when given) and/or
  // options.requests, then waits for the calls in flight. Call once.
  LoadResult Run(absl::Duration duration = absl::ZeroDuration());

 private:
  // A new request numbered `number`, scheduled at `scheduled`, started.
  void StartRequest(int64_t number, absl::Time scheduled)
      ABSL_LOCKS_EXCLUDED(mu_);
  void StartAttempt(RequestRecord* record, int target) ABSL_LOCKS_EXCLUDED(mu_);
  void OnAttemptDone(RequestRecord* record, const grpc::Status& status)
      ABSL_LOCKS_EXCLUDED(mu_);
  // Closed loop: claims the next request number if the budget allows.
  bool ClaimNextLocked(absl::Time now, int64_t* number)
      ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);
  v1::GenerateRequest MakeRequest(const RequestRecord& record) const;

  const LoadOptions options_;
  const RequestPlan plan_;
  const int64_t first_number_;
  const int num_targets_;
  // options_.retry_codes, parsed (ValidateLoadOptions accepted them).
  std::vector<grpc::StatusCode> retry_codes_;
  const std::shared_ptr<CallTransport> transport_;
  std::atomic<uint64_t> round_robin_{0};
  TimerQueue timers_;

  absl::Mutex mu_;
  absl::Time end_of_starts_ ABSL_GUARDED_BY(mu_);  // no request starts after
  int64_t next_number_ ABSL_GUARDED_BY(mu_) = 0;   // requests started so far
  int64_t in_flight_ ABSL_GUARDED_BY(mu_) = 0;
  bool starting_done_ ABSL_GUARDED_BY(mu_) = false;
  absl::Time last_finish_ ABSL_GUARDED_BY(mu_);
  std::deque<std::unique_ptr<RequestRecord>> records_ ABSL_GUARDED_BY(mu_);
  absl::BitGen jitter_ ABSL_GUARDED_BY(mu_);
};

}  // namespace mugl::loadgen

#endif  // MUGL_CLIENT_LOADGEN_LOAD_RUNNER_H_
