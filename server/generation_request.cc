#include "server/generation_request.h"

#include <utility>

#include "server/model_selection.h"

namespace mugl::server {

absl::StatusOr<PreparedGeneration> PrepareGeneration(
    const ModelRegistry& registry, const RequestLimits& limits,
    const v1::GenerateRequest& request, absl::Time deadline,
    ServerMetrics* metrics) {
  PreparedGeneration prepared;
  absl::StatusOr<std::shared_ptr<const LoadedModel>> model =
      SelectModel(registry, request.model(), request.model_version());
  if (!model.ok()) return model.status();
  prepared.model = *std::move(model);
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
  if (metrics != nullptr) {
    metrics->RecordVersionCall(prepared.model->name, prepared.model->version);
  }
  return prepared;
}

}  // namespace mugl::server
