// Admission of Generate calls and the drain before shutdown: counts the calls
// in progress, refuses new ones once draining has begun, and lets shutdown
// wait (up to a deadline) for the admitted ones to finish.
//
// Who may call it: GenerateCall (TryAdmit, Release), the unary calls and the
// admin service (CheckNotDraining), the server's shutdown (StartDraining,
// WaitUntilIdle). Thread-safe.
#ifndef MUGL_SERVER_CORE_CALL_ADMISSION_H_
#define MUGL_SERVER_CORE_CALL_ADMISSION_H_

#include "absl/base/thread_annotations.h"
#include "absl/status/status.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "server/ops/metrics.h"

namespace mugl::server {

class CallAdmission {
 public:
  // `metrics` (may be null) gets mugl_active_generate_calls.
  explicit CallAdmission(ServerMetrics* metrics) : metrics_(metrics) {}

  // Admits a call (true) unless draining has begun (false). Every admitted
  // call must be Released exactly once.
  bool TryAdmit();
  void Release();

  void StartDraining();
  bool draining() const;
  // What every call refused for the drain gets: UNAVAILABLE, "the server is
  // draining; retry elsewhere" (the one spelling of it).
  static absl::Status DrainingError();
  // DrainingError() once draining has begun, else OK.
  absl::Status CheckNotDraining() const;
  int active() const;

  // Waits until no admitted call is left (true) or `deadline` (false).
  bool WaitUntilIdle(absl::Time deadline);

 private:
  ServerMetrics* const metrics_;
  mutable absl::Mutex mu_;
  int active_ ABSL_GUARDED_BY(mu_) = 0;
  bool draining_ ABSL_GUARDED_BY(mu_) = false;
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_CORE_CALL_ADMISSION_H_
