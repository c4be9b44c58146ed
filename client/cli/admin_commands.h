// The admin command of mugl-client: `load-checkpoint PATH` asks the server's
// ModelAdmin service (--admin-target, default localhost:50052) to load and
// swap in a checkpoint from the server's disk, with the bearer token from
// --token or --token-file, and prints the new model; --model names the model
// it becomes the next version of (empty: the server's default model).
//
// Who may call it: mugl_client_main.cc and tests. Runs on the calling thread;
// no shared state.
#ifndef MUGL_CLIENT_CLI_ADMIN_COMMANDS_H_
#define MUGL_CLIENT_CLI_ADMIN_COMMANDS_H_

#include <ostream>
#include <string>

#include "client/cli/client_options.h"

namespace mugl::client {

// Returns the process exit code (exit_code.h).
int RunLoadCheckpoint(const ClientOptions& client, const std::string& path,
                      const std::string& model, bool json, std::ostream& out,
                      std::ostream& err);

}  // namespace mugl::client

#endif  // MUGL_CLIENT_CLI_ADMIN_COMMANDS_H_
