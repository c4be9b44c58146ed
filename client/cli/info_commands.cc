#include "client/cli/info_commands.h"

#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "client/cli/exit_code.h"
#include "client/cli/model_info_text.h"
#include "grpc/health/v1/health.grpc.pb.h"
#include "mugl/v1/motion.grpc.pb.h"

namespace mugl::client {
namespace {

int Fail(std::ostream& err, ExitCode code, absl::string_view message) {
  err << "mugl-client: " << message << "\n";
  return code;
}

// A channel to the main target, or the exit code for why there is none.
std::shared_ptr<grpc::Channel> MainChannel(const ClientOptions& client,
                                           std::ostream& err, int* code) {
  absl::StatusOr<std::shared_ptr<grpc::Channel>> channel =
      MakeChannel(client.main);
  if (!channel.ok()) {
    *code = Fail(err, kExitUsage, channel.status().message());
    return nullptr;
  }
  return *channel;
}

CallOptions WithoutToken(const ClientOptions& client) {
  CallOptions call = client.call;
  call.token.clear();
  return call;
}

}  // namespace

int RunActions(const ClientOptions& client, bool json, std::ostream& out,
               std::ostream& err) {
  int code = kExitOk;
  std::shared_ptr<grpc::Channel> channel = MainChannel(client, err, &code);
  if (channel == nullptr) return code;
  auto stub = v1::MotionGenerator::NewStub(channel);
  grpc::ClientContext context;
  ConfigureContext(WithoutToken(client), &context);
  v1::ListActionsResponse response;
  grpc::Status status =
      stub->ListActions(&context, v1::ListActionsRequest(), &response);
  if (!status.ok()) {
    return Fail(err, ExitCodeFor(status.error_code()),
                DescribeFailure("ListActions", client.main.target, status));
  }
  out << (json ? MessageJson(response) : ActionsText(response));
  return kExitOk;
}

int RunInfo(const ClientOptions& client, bool json, std::ostream& out,
            std::ostream& err) {
  int code = kExitOk;
  std::shared_ptr<grpc::Channel> channel = MainChannel(client, err, &code);
  if (channel == nullptr) return code;
  auto stub = v1::MotionGenerator::NewStub(channel);
  grpc::ClientContext context;
  ConfigureContext(WithoutToken(client), &context);
  v1::ModelInfo info;
  grpc::Status status =
      stub->GetModelInfo(&context, v1::GetModelInfoRequest(), &info);
  if (!status.ok()) {
    return Fail(err, ExitCodeFor(status.error_code()),
                DescribeFailure("GetModelInfo", client.main.target, status));
  }
  out << (json ? MessageJson(info) : ModelInfoText(info));
  return kExitOk;
}

int RunHealth(const ClientOptions& client, const std::string& service,
              std::ostream& out, std::ostream& err) {
  int code = kExitOk;
  std::shared_ptr<grpc::Channel> channel = MainChannel(client, err, &code);
  if (channel == nullptr) return code;
  auto stub = grpc::health::v1::Health::NewStub(channel);
  grpc::ClientContext context;
  ConfigureContext(WithoutToken(client), &context);
  grpc::health::v1::HealthCheckRequest request;
  request.set_service(service);
  grpc::health::v1::HealthCheckResponse response;
  grpc::Status status = stub->Check(&context, request, &response);
  if (status.error_code() == grpc::StatusCode::NOT_FOUND) {
    return Fail(err, kExitInvalidArgument,
                absl::StrCat("the server at ", client.main.target,
                             " has no service called \"", service, "\""));
  }
  if (!status.ok()) {
    return Fail(err, ExitCodeFor(status.error_code()),
                DescribeFailure("Health/Check", client.main.target, status));
  }
  const std::string name =
      grpc::health::v1::HealthCheckResponse::ServingStatus_Name(
          response.status());
  out << name << "\n";
  switch (response.status()) {
    case grpc::health::v1::HealthCheckResponse::SERVING:
      return kExitOk;
    case grpc::health::v1::HealthCheckResponse::NOT_SERVING:
      err << "mugl-client: the server at " << client.main.target
          << " is up but not serving (no model loaded yet, or shutting "
             "down)\n";
      return kExitUnavailable;
    case grpc::health::v1::HealthCheckResponse::SERVICE_UNKNOWN:
      return kExitInvalidArgument;
    default:
      return kExitOther;
  }
}

}  // namespace mugl::client
