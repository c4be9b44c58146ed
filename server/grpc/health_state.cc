#include "server/grpc/health_state.h"

namespace mugl::server {

void HealthState::Attach(grpc::HealthCheckServiceInterface* service) {
  absl::MutexLock lock(&mu_);
  service_ = service;
  PublishLocked();
}

void HealthState::SetModelLoaded() {
  absl::MutexLock lock(&mu_);
  model_loaded_ = true;
  PublishLocked();
}

void HealthState::SetDraining() {
  absl::MutexLock lock(&mu_);
  draining_ = true;
  PublishLocked();
}

bool HealthState::serving() const {
  absl::MutexLock lock(&mu_);
  return model_loaded_ && !draining_;
}

void HealthState::PublishLocked() {
  if (service_ == nullptr) return;
  const bool serving = model_loaded_ && !draining_;
  service_->SetServingStatus("", serving);
  service_->SetServingStatus(kMotionServiceName, serving);
}

}  // namespace mugl::server
