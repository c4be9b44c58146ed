#include "server/admin_service.h"

#include <utility>

#include "absl/time/clock.h"
#include "server/checkpoint_path_policy.h"
#include "server/log.h"
#include "server/proto_conversion.h"
#include "server/status_util.h"

namespace mugl::server {
namespace {

constexpr absl::string_view kService = "mugl.v1.ModelAdmin";

}  // namespace

AdminService::AdminService(AdminDependencies deps)
    : deps_(std::move(deps)), token_check_(deps_.admin_token) {}

absl::Status AdminService::Authenticate(
    const grpc::ServerContext& context) const {
  if (!token_check_.enabled()) return absl::OkStatus();
  const auto& metadata = context.client_metadata();
  auto it = metadata.find("authorization");
  const absl::string_view value =
      it == metadata.end()
          ? absl::string_view()
          : absl::string_view(it->second.data(), it->second.size());
  absl::Status status = token_check_.Check(value);
  if (!status.ok()) {
    LogEvent(LogLevel::kWarning, "admin_unauthenticated",
             {{"peer", context.peer()}, {"error", status.message()}});
  }
  return status;
}

grpc::Status AdminService::Done(absl::string_view method, absl::Time started,
                                const absl::Status& status) const {
  const grpc::Status grpc_status = ToGrpcStatus(status);
  if (deps_.metrics != nullptr) {
    deps_.metrics->RecordRequest(kGrpcProtocol, kService, method,
                                 GrpcCodeName(grpc_status.error_code()),
                                 absl::Now() - started);
  }
  return grpc_status;
}

absl::Status AdminService::DoLoad(const grpc::ServerContext& context,
                                  const v1::LoadCheckpointRequest& request,
                                  v1::ModelInfo* response) {
  if (absl::Status auth = Authenticate(context); !auth.ok()) return auth;
  if (deps_.admission->draining()) {
    return absl::UnavailableError("the server is draining");
  }
  absl::StatusOr<std::string> path =
      ResolveCheckpointPath(deps_.checkpoint_dir, request.path());
  if (!path.ok()) {
    LogEvent(LogLevel::kWarning, "checkpoint_path_refused",
             {{"path", request.path()},
              {"peer", context.peer()},
              {"error", path.status().message()}});
    return path.status();
  }
  absl::StatusOr<std::shared_ptr<const LoadedModel>> model =
      deps_.registry->Load(*path);
  if (!model.ok()) return model.status();
  ModelInfoToProto(**model, response);
  return absl::OkStatus();
}

grpc::Status AdminService::LoadCheckpoint(
    grpc::ServerContext* context, const v1::LoadCheckpointRequest* request,
    v1::ModelInfo* response) {
  const absl::Time started = absl::Now();
  return Done("LoadCheckpoint", started, DoLoad(*context, *request, response));
}

grpc::Status AdminService::GetModelInfo(grpc::ServerContext* context,
                                        const v1::GetModelInfoRequest*,
                                        v1::ModelInfo* response) {
  const absl::Time started = absl::Now();
  absl::Status status = Authenticate(*context);
  if (status.ok()) {
    std::shared_ptr<const LoadedModel> model = deps_.registry->Current();
    if (model == nullptr) {
      status = absl::UnavailableError("no model is loaded yet");
    } else {
      ModelInfoToProto(*model, response);
    }
  }
  return Done("GetModelInfo", started, status);
}

}  // namespace mugl::server
