#include "server/generation_request.h"

#include <utility>

namespace mugl::server {

absl::StatusOr<PreparedGeneration> PrepareGeneration(
    const ModelRegistry& registry, const RequestLimits& limits,
    const v1::GenerateRequest& request, absl::Time deadline) {
  PreparedGeneration prepared;
  prepared.model = registry.Current();
  if (prepared.model == nullptr) {
    return absl::UnavailableError("no model is loaded yet");
  }
  absl::StatusOr<ValidatedGenerateRequest> validated = ValidateGenerateRequest(
      request, *prepared.model, limits, &PickRandomSeed);
  if (!validated.ok()) return validated.status();
  prepared.request = *validated;

  GenerationJobSpec& job = prepared.job;
  job.model = prepared.model;
  job.class_id = prepared.request.class_id;
  job.viewpoint = prepared.request.viewpoint;
  job.seed = prepared.request.seed;
  job.options = prepared.request.options;
  job.count = prepared.request.count;
  job.deadline = deadline;
  job.flow_controlled = true;
  return prepared;
}

}  // namespace mugl::server
