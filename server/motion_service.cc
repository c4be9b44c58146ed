#include "server/motion_service.h"

#include "absl/time/clock.h"
#include "server/proto_conversion.h"
#include "server/status_util.h"

namespace mugl::server {

grpc::ServerWriteReactor<v1::Motion>* MotionService::Generate(
    grpc::CallbackServerContext* context, const v1::GenerateRequest* request) {
  return GenerateReactor::Start(deps_, context, *request);
}

absl::StatusOr<std::shared_ptr<const LoadedModel>> MotionService::ServingModel()
    const {
  if (deps_.admission->draining()) {
    return absl::UnavailableError("the server is draining; retry elsewhere");
  }
  std::shared_ptr<const LoadedModel> model = deps_.registry->Current();
  if (model == nullptr) return absl::UnavailableError("no model is loaded yet");
  return model;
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
    grpc::CallbackServerContext* context, const v1::ListActionsRequest*,
    v1::ListActionsResponse* response) {
  const absl::Time started = absl::Now();
  absl::StatusOr<std::shared_ptr<const LoadedModel>> model = ServingModel();
  if (model.ok()) ActionsToProto(**model, response);
  return FinishUnary(context, "ListActions", started, model.status());
}

grpc::ServerUnaryReactor* MotionService::GetModelInfo(
    grpc::CallbackServerContext* context, const v1::GetModelInfoRequest*,
    v1::ModelInfo* response) {
  const absl::Time started = absl::Now();
  absl::StatusOr<std::shared_ptr<const LoadedModel>> model = ServingModel();
  if (model.ok()) ModelInfoToProto(**model, response);
  return FinishUnary(context, "GetModelInfo", started, model.status());
}

}  // namespace mugl::server
