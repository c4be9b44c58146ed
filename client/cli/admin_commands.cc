#include "client/cli/admin_commands.h"

#include <memory>
#include <string>

#include "absl/strings/str_cat.h"
#include "client/cli/exit_code.h"
#include "client/cli/model_info_text.h"
#include "mugl/v1/admin.grpc.pb.h"

namespace mugl::client {

int RunLoadCheckpoint(const ClientOptions& client, const std::string& path,
                      bool json, std::ostream& out, std::ostream& err) {
  absl::StatusOr<std::shared_ptr<grpc::Channel>> channel =
      MakeChannel(client.admin);
  if (!channel.ok()) {
    err << "mugl-client: " << channel.status().message() << "\n";
    return kExitUsage;
  }
  auto stub = v1::ModelAdmin::NewStub(*channel);
  grpc::ClientContext context;
  ConfigureContext(client.call, &context);
  v1::LoadCheckpointRequest request;
  request.set_path(path);
  v1::ModelInfo info;
  grpc::Status status = stub->LoadCheckpoint(&context, request, &info);
  if (!status.ok()) {
    err << "mugl-client: "
        << DescribeFailure("LoadCheckpoint", client.admin.target, status)
        << "\n";
    if (status.error_code() == grpc::StatusCode::UNIMPLEMENTED) {
      err << "mugl-client: (the admin service has its own port; see "
             "--admin-target)\n";
    }
    if (status.error_code() != grpc::StatusCode::UNAUTHENTICATED &&
        status.error_code() != grpc::StatusCode::PERMISSION_DENIED &&
        status.error_code() != grpc::StatusCode::UNAVAILABLE) {
      err << "mugl-client: the server keeps serving its previous model\n";
    }
    return ExitCodeFor(status.error_code());
  }
  if (json) {
    out << MessageJson(info);
  } else {
    out << "loaded " << info.model_version() << " from "
        << info.checkpoint_path() << "\n"
        << ModelInfoText(info);
  }
  return kExitOk;
}

}  // namespace mugl::client
