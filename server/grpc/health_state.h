// What the standard grpc.health.v1.Health service reports, for the overall
// server ("") and for "mugl.v1.MotionGenerator": SERVING once a model is
// loaded, NOT_SERVING before that and from the start of draining on (for
// good).
//
// Who may call it: the server (Attach, SetDraining) and the registry's swap
// callback (SetModelLoaded). Thread-safe.
#ifndef MUGL_SERVER_GRPC_HEALTH_STATE_H_
#define MUGL_SERVER_GRPC_HEALTH_STATE_H_

#include <grpcpp/health_check_service_interface.h>

#include "absl/base/thread_annotations.h"
#include "absl/synchronization/mutex.h"
#include "server/core/call_record.h"

namespace mugl::server {

class HealthState {
 public:
  // The service to publish to (the main server's); may be null (no health
  // service). Publishes the current state at once.
  void Attach(grpc::HealthCheckServiceInterface* service);
  void SetModelLoaded();
  void SetDraining();
  bool serving() const;

 private:
  void PublishLocked() ABSL_EXCLUSIVE_LOCKS_REQUIRED(mu_);

  mutable absl::Mutex mu_;
  grpc::HealthCheckServiceInterface* service_ ABSL_GUARDED_BY(mu_) = nullptr;
  bool model_loaded_ ABSL_GUARDED_BY(mu_) = false;
  bool draining_ ABSL_GUARDED_BY(mu_) = false;
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_GRPC_HEALTH_STATE_H_
