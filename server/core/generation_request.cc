#include "server/core/generation_request.h"

#include <memory>
#include <utility>

#include "server/core/model_selection.h"

namespace mugl::server {

absl::StatusOr<GenerationJobSpec> PrepareGeneration(
    const ModelRegistry& registry, const RequestLimits& limits,
    const v1::GenerateRequest& request, absl::Time deadline,
    ServerMetrics* metrics) {
  absl::StatusOr<std::shared_ptr<const LoadedModel>> model =
      SelectModel(registry, request.model(), request.model_version());
  if (!model.ok()) return model.status();
  absl::StatusOr<GenerationRequest> validated =
      ValidateGenerateRequest(request, **model, limits, &PickRandomSeed);
  if (!validated.ok()) return validated.status();
  GenerationJobSpec job;
  job.model = *std::move(model);
  job.request = *validated;
  job.deadline = deadline;
  job.flow_controlled = true;
  if (metrics != nullptr) {
    metrics->RecordVersionCall(job.model->name, job.model->version);
  }
  return job;
}

}  // namespace mugl::server
