#include "server/core/call_admission.h"

namespace mugl::server {

bool CallAdmission::TryAdmit() {
  absl::MutexLock lock(&mu_);
  if (draining_) return false;
  ++active_;
  if (metrics_ != nullptr) metrics_->SetActiveGenerateCalls(active_);
  return true;
}

void CallAdmission::Release() {
  absl::MutexLock lock(&mu_);
  --active_;
  if (metrics_ != nullptr) metrics_->SetActiveGenerateCalls(active_);
}

void CallAdmission::StartDraining() {
  absl::MutexLock lock(&mu_);
  draining_ = true;
}

bool CallAdmission::draining() const {
  absl::MutexLock lock(&mu_);
  return draining_;
}

absl::Status CallAdmission::DrainingError() {
  return absl::UnavailableError("the server is draining; retry elsewhere");
}

absl::Status CallAdmission::CheckNotDraining() const {
  return draining() ? DrainingError() : absl::OkStatus();
}

int CallAdmission::active() const {
  absl::MutexLock lock(&mu_);
  return active_;
}

bool CallAdmission::WaitUntilIdle(absl::Time deadline) {
  absl::MutexLock lock(&mu_);
  auto idle = [this]()
                  ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_) { return active_ == 0; };
  return mu_.AwaitWithDeadline(absl::Condition(&idle), deadline);
}

}  // namespace mugl::server
