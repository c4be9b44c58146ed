#include "server/grpc/motion_service.h"

#include "absl/time/clock.h"
#include "server/core/call_record.h"
#include "server/grpc/generate_reactor.h"
#include "server/grpc/status_util.h"
#include "server/grpc/timeline_reactor.h"

namespace mugl::server {

grpc::ServerWriteReactor<v1::Motion>* MotionService::Generate(
    grpc::CallbackServerContext* context, const v1::GenerateRequest* request) {
  return GenerateReactor::Start(deps_, context, *request);
}

grpc::ServerWriteReactor<v1::TimelinePart>* MotionService::GenerateTimeline(
    grpc::CallbackServerContext* context,
    const v1::GenerateTimelineRequest* request) {
  return TimelineReactor::Start(deps_, context, *request);
}

grpc::ServerUnaryReactor* MotionService::FinishUnary(
    grpc::CallbackServerContext* context, absl::string_view method,
    absl::Time started, const absl::Status& status) {
  RecordCall(deps_.metrics, kGrpcProtocol, method, status.code(), started);
  grpc::ServerUnaryReactor* reactor = context->DefaultReactor();
  reactor->Finish(ToGrpcStatus(status));
  return reactor;
}

grpc::ServerUnaryReactor* MotionService::ListActions(
    grpc::CallbackServerContext* context, const v1::ListActionsRequest* request,
    v1::ListActionsResponse* response) {
  const absl::Time started = absl::Now();
  return FinishUnary(context, "ListActions", started,
                     unary_.ListActions(*request, response));
}

grpc::ServerUnaryReactor* MotionService::GetModelInfo(
    grpc::CallbackServerContext* context,
    const v1::GetModelInfoRequest* request, v1::ModelInfo* response) {
  const absl::Time started = absl::Now();
  return FinishUnary(context, "GetModelInfo", started,
                     unary_.GetModelInfo(*request, response));
}

grpc::ServerUnaryReactor* MotionService::ListModels(
    grpc::CallbackServerContext* context, const v1::ListModelsRequest* request,
    v1::ListModelsResponse* response) {
  const absl::Time started = absl::Now();
  return FinishUnary(context, "ListModels", started,
                     unary_.ListModels(*request, response));
}

}  // namespace mugl::server
