#include "server/motion_service.h"

#include "absl/time/clock.h"
#include "server/model_selection.h"
#include "server/proto_conversion.h"
#include "server/status_util.h"

namespace mugl::server {

grpc::ServerWriteReactor<v1::Motion>* MotionService::Generate(
    grpc::CallbackServerContext* context, const v1::GenerateRequest* request) {
  return GenerateReactor::Start(deps_, context, *request);
}

absl::StatusOr<std::shared_ptr<const LoadedModel>> MotionService::ServingModel(
    absl::string_view model, absl::string_view model_version) const {
  if (deps_.admission->draining()) {
    return absl::UnavailableError("the server is draining; retry elsewhere");
  }
  return SelectModel(*deps_.registry, model, model_version);
}

grpc::ServerUnaryReactor* MotionService::FinishUnary(
    grpc::CallbackServerContext* context, absl::string_view method,
    absl::Time started, const absl::Status& status) {
  const grpc::Status grpc_status = ToGrpcStatus(status);
  if (deps_.metrics != nullptr) {
    deps_.metrics->RecordRequest(kGrpcProtocol, "mugl.v1.MotionGenerator",
                                 method, GrpcCodeName(grpc_status.error_code()),
                                 absl::Now() - started);
  }
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  reactor->Finish(grpc_status);
  return reactor;
}

grpc::ServerUnaryReactor* MotionService::ListActions(
    grpc::CallbackServerContext* context, const v1::ListActionsRequest* request,
    v1::ListActionsResponse* response) {
  const absl::Time started = absl::Now();
  absl::StatusOr<std::shared_ptr<const LoadedModel>> model =
      ServingModel(request->model(), request->model_version());
  if (model.ok()) ActionsToProto(**model, response);
  return FinishUnary(context, "ListActions", started, model.status());
}

grpc::ServerUnaryReactor* MotionService::GetModelInfo(
    grpc::CallbackServerContext* context,
    const v1::GetModelInfoRequest* request, v1::ModelInfo* response) {
  const absl::Time started = absl::Now();
  absl::StatusOr<std::shared_ptr<const LoadedModel>> model =
      ServingModel(request->model(), request->model_version());
  if (model.ok()) {
    ModelInfoToProto(**model, deps_.registry->LabelsOf(**model), response);
  }
  return FinishUnary(context, "GetModelInfo", started, model.status());
}

grpc::ServerUnaryReactor* MotionService::ListModels(
    grpc::CallbackServerContext* context, const v1::ListModelsRequest*,
    v1::ListModelsResponse* response) {
  const absl::Time started = absl::Now();
  absl::Status status;
  if (deps_.admission->draining()) {
    status = absl::UnavailableError("the server is draining; retry elsewhere");
  } else {
    ModelsToProto(deps_.registry->Snapshot(), response);
  }
  return FinishUnary(context, "ListModels", started, status);
}

}  // namespace mugl::server
