#include "server/core/unary_calls.h"

#include "server/core/model_selection.h"
#include "server/core/proto_conversion.h"

namespace mugl::server {

absl::StatusOr<std::shared_ptr<const LoadedModel>> UnaryCalls::ServingModel(
    absl::string_view model, absl::string_view version_selector) const {
  if (absl::Status serving = deps_.admission->CheckNotDraining();
      !serving.ok()) {
    return serving;
  }
  return SelectModel(*deps_.registry, model, version_selector);
}

absl::Status UnaryCalls::ListActions(const v1::ListActionsRequest& request,
                                     v1::ListActionsResponse* response) const {
  absl::StatusOr<std::shared_ptr<const LoadedModel>> model =
      ServingModel(request.model(), request.model_version());
  if (model.ok()) ActionsToProto(**model, response);
  return model.status();
}

absl::Status UnaryCalls::GetModelInfo(const v1::GetModelInfoRequest& request,
                                      v1::ModelInfo* response) const {
  absl::StatusOr<std::shared_ptr<const LoadedModel>> model =
      ServingModel(request.model(), request.model_version());
  if (model.ok()) {
    ModelInfoToProto(**model, deps_.registry->LabelsOf(**model), response);
  }
  return model.status();
}

absl::Status UnaryCalls::ListModels(const v1::ListModelsRequest&,
                                    v1::ListModelsResponse* response) const {
  if (absl::Status serving = deps_.admission->CheckNotDraining();
      !serving.ok()) {
    return serving;
  }
  ModelsToProto(deps_.registry->Snapshot(), response);
  return absl::OkStatus();
}

absl::Status UnaryCalls::Ready(absl::string_view model,
                               absl::string_view version_selector) const {
  return ServingModel(model, version_selector).status();
}

}  // namespace mugl::server
