#include "client/cli/info_commands.h"

#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/str_cat.h"
#include "client/cli/command_failure.h"
#include "client/cli/exit_code.h"
#include "client/cli/model_info_text.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "mugl/v1/motion.grpc.pb.h"

namespace mugl::client {
namespace {

// A channel to the main target, or the usage failure for why there is none.
absl::StatusOr<std::shared_ptr<grpc::Channel>> MainChannel(
    const ClientOptions& client) {
  absl::StatusOr<std::shared_ptr<grpc::Channel>> channel =
      MakeChannel(client.main);
  if (!channel.ok()) return UsageFailure(channel.status().message());
  return channel;
}

CallOptions WithoutToken(const ClientOptions& client) {
  CallOptions call = client.call;
  call.token.clear();
  return call;
}

}  // namespace

int RunActions(const ClientOptions& client, const ModelSelector& selector,
               bool json, std::ostream& out, std::ostream& err) {
  absl::StatusOr<std::shared_ptr<grpc::Channel>> channel = MainChannel(client);
  if (!channel.ok()) return ReportFailure(err, channel.status());
  auto stub = v1::MotionGenerator::NewStub(*channel);
  grpc::ClientContext context;
  ConfigureContext(WithoutToken(client), &context);
  v1::ListActionsRequest request;
  ApplyModelSelector(selector, &request);
  v1::ListActionsResponse response;
  grpc::Status status = stub->ListActions(&context, request, &response);
  if (!status.ok()) {
    return ReportFailure(
        err,
        ModelCallFailure("ListActions", client.main.target, selector, status));
  }
  out << (json ? MessageJson(response) : ActionsText(response));
  return kExitOk;
}

int RunInfo(const ClientOptions& client, const ModelSelector& selector,
            bool json, std::ostream& out, std::ostream& err) {
  absl::StatusOr<std::shared_ptr<grpc::Channel>> channel = MainChannel(client);
  if (!channel.ok()) return ReportFailure(err, channel.status());
  auto stub = v1::MotionGenerator::NewStub(*channel);
  grpc::ClientContext context;
  ConfigureContext(WithoutToken(client), &context);
  v1::GetModelInfoRequest request;
  ApplyModelSelector(selector, &request);
  v1::ModelInfo info;
  grpc::Status status = stub->GetModelInfo(&context, request, &info);
  if (!status.ok()) {
    return ReportFailure(
        err,
        ModelCallFailure("GetModelInfo", client.main.target, selector, status));
  }
  out << (json ? MessageJson(info) : ModelInfoText(info));
  return kExitOk;
}

int RunModels(const ClientOptions& client, bool json, std::ostream& out,
              std::ostream& err) {
  absl::StatusOr<std::shared_ptr<grpc::Channel>> channel = MainChannel(client);
  if (!channel.ok()) return ReportFailure(err, channel.status());
  auto stub = v1::MotionGenerator::NewStub(*channel);
  grpc::ClientContext context;
  ConfigureContext(WithoutToken(client), &context);
  v1::ListModelsResponse response;
  grpc::Status status =
      stub->ListModels(&context, v1::ListModelsRequest(), &response);
  if (!status.ok()) {
    return ReportFailure(err,
                         CallFailure("ListModels", client.main.target, status));
  }
  out << (json ? MessageJson(response) : ModelsText(response));
  return kExitOk;
}

int RunHealth(const ClientOptions& client, const std::string& service,
              std::ostream& out, std::ostream& err) {
  absl::StatusOr<std::shared_ptr<grpc::Channel>> channel = MainChannel(client);
  if (!channel.ok()) return ReportFailure(err, channel.status());
  auto stub = grpc::health::v1::Health::NewStub(*channel);
  grpc::ClientContext context;
  ConfigureContext(WithoutToken(client), &context);
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  grpc::health::v1::HealthCheckResponse response;
  grpc::Status status = stub->Check(&context, request, &response);
  if (status.error_code() == grpc::StatusCode::NOT_FOUND) {
    return ReportFailure(
        err, WithExitCode(absl::NotFoundError(absl::StrCat(
                              "the server at ", client.main.target,
                              " has no service called \"", service, "\"")),
                          kExitInvalidArgument));
  }
  if (!status.ok()) {
    return ReportFailure(
        err, CallFailure("Health/Check", client.main.target, status));
  }
  const std::string name =
      grpc::health::v1::HealthCheckResponse::ServingStatus_Name(
          response.status());
  out << name << "\n";
  switch (response.status()) {
    case grpc::health::v1::HealthCheckResponse::SERVING:
      return kExitOk;
    case grpc::health::v1::HealthCheckResponse::NOT_SERVING:
      return ReportFailure(
          err, WithExitCode(absl::UnavailableError(absl::StrCat(
                                "the server at ", client.main.target,
                                " is up but not serving (no model loaded yet, "
                                "or shutting down)")),
                            kExitUnavailable));
    case grpc::health::v1::HealthCheckResponse::SERVICE_UNKNOWN:
      return kExitInvalidArgument;
    default:
      return kExitOther;
  }
}

}  // namespace mugl::client
