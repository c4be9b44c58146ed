#include "client/cli/admin_commands.h"

#include <memory>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "client/cli/command_failure.h"
#include "client/cli/exit_code.h"
#include "client/cli/model_info_text.h"
#include "mugl/v1/admin.grpc.pb.h"

namespace mugl::client {

int RunLoadCheckpoint(const ClientOptions& client, const std::string& path,
                      const std::string& model, bool json, std::ostream& out,
                      std::ostream& err) {
  absl::StatusOr<std::shared_ptr<grpc::Channel>> channel =
      MakeChannel(client.admin);
  if (!channel.ok()) {
    return ReportFailure(err, UsageFailure(channel.status().message()));
  }
  auto stub = v1::ModelAdmin::NewStub(*channel);
  grpc::ClientContext context;
  ConfigureContext(client.call, &context);
  v1::LoadCheckpointRequest request;
  request.set_path(path);
  request.set_model(model);
  v1::ModelInfo info;
  grpc::Status status = stub->LoadCheckpoint(&context, request, &info);
  if (!status.ok()) {
    absl::Status failure =
        CallFailure("LoadCheckpoint", client.admin.target, status);
    // Hints on further lines, each with the prefix ReportFailure writes.
    std::string message(failure.message());
    if (status.error_code() == grpc::StatusCode::UNIMPLEMENTED) {
      absl::StrAppend(&message, "\n", kMessagePrefix,
                      "(the admin service has its own port; see "
                      "--admin-target)");
    }
    if (status.error_code() != grpc::StatusCode::UNAUTHENTICATED &&
        status.error_code() != grpc::StatusCode::PERMISSION_DENIED &&
        status.error_code() != grpc::StatusCode::UNAVAILABLE) {
      absl::StrAppend(&message, "\n", kMessagePrefix,
                      "the server keeps serving its previous model");
    }
    return ReportFailure(err, absl::Status(failure.code(), message));
  }
  if (json) {
    out << MessageJson(info);
  } else {
    out << "loaded " << info.model_version() << " from "
        << info.checkpoint_path();
    if (!info.model().empty()) {
      out << " as model " << info.model() << " version " << info.version();
    }
    out << "\n" << ModelInfoText(info);
  }
  return kExitOk;
}

}  // namespace mugl::client
