// The read-only commands of mugl-client:
//   actions          the classes (MotionGenerator.ListActions)
//   info             the model (MotionGenerator.GetModelInfo)
//   models           every model and version (MotionGenerator.ListModels)
//   health           grpc.health.v1.Health/Check on the main target
// each as a readable table, or as JSON (protobuf's JSON mapping) with --json.
//
// Who may call it: mugl_client_main.cc and tests. Runs on the calling thread;
// no shared state.
#ifndef MUGL_CLIENT_CLI_INFO_COMMANDS_H_
#define MUGL_CLIENT_CLI_INFO_COMMANDS_H_

#include <ostream>
#include <string>

#include "client/cli/client_options.h"
#include "client/cli/model_selector.h"

namespace mugl::client {

// Each returns the process exit code (exit_code.h). `selector` picks the
// model version asked about (empty: the server's defaults).
int RunActions(const ClientOptions& client, const ModelSelector& selector,
               bool json, std::ostream& out, std::ostream& err);
int RunInfo(const ClientOptions& client, const ModelSelector& selector,
            bool json, std::ostream& out, std::ostream& err);
int RunModels(const ClientOptions& client, bool json, std::ostream& out,
              std::ostream& err);
// Prints SERVING, NOT_SERVING...; exit 0 only for SERVING, 4 for
// NOT_SERVING, 3 for a service the server does not know.
int RunHealth(const ClientOptions& client, const std::string& service,
              std::ostream& out, std::ostream& err);

}  // namespace mugl::client

#endif  // MUGL_CLIENT_CLI_INFO_COMMANDS_H_
