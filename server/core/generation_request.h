// Turns a GenerateRequest into a job for the scheduler: pins the model
// version its selectors name (model_selection.h), validates the request
// against it and the server's limits (request_validation.h), and fills a
// GenerationJobSpec (all but its sink). GenerateCall (generate_call.h) calls
// it for both edges, so both protocols validate alike and the same request
// gives the same motions.
//
// Who may call it: GenerateCall, after admitting the call. Stateless;
// thread-safe.
#ifndef MUGL_SERVER_CORE_GENERATION_REQUEST_H_
#define MUGL_SERVER_CORE_GENERATION_REQUEST_H_

#include "absl/status/statusor.h"
#include "absl/time/time.h"
#include "mugl/v1/motion.pb.h"
#include "server/batching/generation_job.h"
#include "server/core/request_validation.h"
#include "server/models/model_registry.h"
#include "server/ops/metrics.h"

namespace mugl::server {

// The job for `request`: its model pinned, its fields validated in
// job.request, flow_controlled set, everything but the sink. UNAVAILABLE
// while no model is loaded; NOT_FOUND for a model or version not served;
// InvalidArgument from ValidateGenerateRequest. Queued work is dropped at
// `deadline`. Counts the call on its version (mugl_model_calls_total).
absl::StatusOr<GenerationJobSpec> PrepareGeneration(
    const ModelRegistry& registry, const RequestLimits& limits,
    const v1::GenerateRequest& request, absl::Time deadline,
    ServerMetrics* metrics);

}  // namespace mugl::server

#endif  // MUGL_SERVER_CORE_GENERATION_REQUEST_H_
