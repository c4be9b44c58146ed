#include "server/grpc/admin_service.h"

#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "model/checkpoint.h"
#include "motion/model_repository_layout.h"
#include "server/core/model_selection.h"
#include "server/core/proto_conversion.h"
#include "server/grpc/status_util.h"
#include "server/ops/log.h"
#include "server/security/checkpoint_path_policy.h"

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
  if (absl::Status serving = deps_.admission->CheckNotDraining();
      !serving.ok()) {
    return serving;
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
  if (!request.model().empty()) {
    if (absl::Status valid = ValidateModelName(request.model()); !valid.ok()) {
      return valid;
    }
  }
  absl::StatusOr<std::shared_ptr<const LoadedModel>> model =
      deps_.watcher != nullptr && !deps_.watcher->root().empty()
          ? AddToRepository(request.model(), *path)
          : deps_.registry->LoadNextVersion(request.model(), *path);
  if (!model.ok()) return model.status();
  ModelInfoToProto(**model, deps_.registry->LabelsOf(**model), response);
  return absl::OkStatus();
}

absl::StatusOr<std::shared_ptr<const LoadedModel>>
AdminService::AddToRepository(const std::string& requested_model,
                              const std::string& path) {
  std::string model = requested_model;
  if (model.empty()) model = deps_.registry->Snapshot().default_model;
  if (model.empty()) {
    return absl::InvalidArgumentError(
        "model: the server has no default model; name the model to add the "
        "version to");
  }
  const std::string& root = deps_.watcher->root();
  // A broken file never reaches the repository, which other servers read.
  if (absl::StatusOr<CheckpointSummary> verified = InspectCheckpoint(path);
      !verified.ok()) {
    return MapLoadError(verified.status(), path);
  }
  absl::StatusOr<int64_t> version = AddVersionFromFile(root, model, path);
  if (!version.ok()) {
    return absl::FailedPreconditionError(
        absl::StrCat("cannot add the checkpoint to the model repository ", root,
                     ": ", version.status().message()));
  }
  LogEvent(LogLevel::kInfo, "model_version_written",
           {{"model", model}, {"version", *version}, {"source", path}});
  // Load it from there now, as the next poll would (and as every other
  // server sharing the repository will).
  if (absl::Status polled = deps_.watcher->PollNow(); !polled.ok()) {
    return absl::FailedPreconditionError(
        absl::StrCat("model repository ", root, ": ", polled.message()));
  }
  const std::string selector = absl::StrCat(*version);
  absl::StatusOr<std::shared_ptr<const LoadedModel>> loaded =
      deps_.registry->Resolve(model, selector);
  if (loaded.ok()) return loaded;
  for (const ModelStatusSnapshot& known : deps_.registry->Snapshot().models) {
    if (known.name != model) continue;
    for (const VersionStatus& status : known.versions) {
      if (status.version == *version && status.state == VersionState::kFailed) {
        return absl::Status(status.error_code == absl::StatusCode::kOk
                                ? absl::StatusCode::kFailedPrecondition
                                : status.error_code,
                            status.error);
      }
    }
  }
  return absl::FailedPreconditionError(
      absl::StrCat("version ", *version, " of model \"", model,
                   "\" was written to the repository but is not available: ",
                   loaded.status().message()));
}

grpc::Status AdminService::LoadCheckpoint(
    grpc::ServerContext* context, const v1::LoadCheckpointRequest* request,
    v1::ModelInfo* response) {
  const absl::Time started = absl::Now();
  return Done("LoadCheckpoint", started, DoLoad(*context, *request, response));
}

grpc::Status AdminService::GetModelInfo(grpc::ServerContext* context,
                                        const v1::GetModelInfoRequest* request,
                                        v1::ModelInfo* response) {
  const absl::Time started = absl::Now();
  absl::Status status = Authenticate(*context);
  if (status.ok()) {
    absl::StatusOr<std::shared_ptr<const LoadedModel>> model = SelectModel(
        *deps_.registry, request->model(), request->model_version());
    status = model.status();
    if (model.ok()) {
      ModelInfoToProto(**model, deps_.registry->LabelsOf(**model), response);
    }
  }
  return Done("GetModelInfo", started, status);
}

}  // namespace mugl::server
