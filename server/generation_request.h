// Turns a GenerateRequest into a job for the scheduler: pins the model
// version its selectors name (model_selection.h), validates the request against
// it and the server's limits, and fills a GenerationJobSpec (all but its sink).
// The gRPC Generate reactor and the HTTP motion stream share it, so both
// protocols validate alike and the same request gives the same motions.
//
// Who may call it: the Generate reactor and the HTTP motion stream, after
// admitting the call. Stateless; thread-safe.
#ifndef MUGL_SERVER_GENERATION_REQUEST_H_
#define MUGL_SERVER_GENERATION_REQUEST_H_

#include <memory>

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "mugl/v1/motion.pb.h"
#include "server/generation_job.h"
#include "server/loaded_model.h"
#include "server/metrics.h"
#include "server/model_registry.h"
#include "server/request_validation.h"

namespace mugl::server {

struct PreparedGeneration {
  std::shared_ptr<const LoadedModel> model;  // pinned; not null
  ValidatedGenerateRequest request;
  // Everything but `sink`; flow_controlled is set.
  GenerationJobSpec job;
};

// UNAVAILABLE while no model is loaded; NOT_FOUND for a model or version not
// served; InvalidArgument from ValidateGenerateRequest. Queued work is dropped
// at `deadline`.
absl::StatusOr<PreparedGeneration> PrepareGeneration(
    const ModelRegistry& registry, const RequestLimits& limits,
    const v1::GenerateRequest& request, absl::Time deadline,
    ServerMetrics* metrics);

}  // namespace mugl::server

#endif  // MUGL_SERVER_GENERATION_REQUEST_H_
