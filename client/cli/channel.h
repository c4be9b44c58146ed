// Opens the gRPC channel to a mugl-server address: plaintext by default, TLS
// with the system's root certificates or a given CA file. Shared by
// mugl-client and mugl-loadgen.
//
// Who may call it: the client's commands and the load generator. Stateless;
// thread-safe.
#ifndef MUGL_CLIENT_CLI_CHANNEL_H_
#define MUGL_CLIENT_CLI_CHANNEL_H_

#include <grpcpp/grpcpp.h>

#include <memory>
#include <string>

#include "absl/status/statusor.h"

namespace mugl::client {

struct ChannelOptions {
  std::string target = "localhost:50051";  // host:port
  bool tls = false;                        // implied by ca_cert_path
  // PEM root certificates to trust instead of the system's.
  std::string ca_cert_path;
  // The name the server's certificate must carry, when not the target's
  // host (e.g. "localhost" for a certificate made for tests).
  std::string tls_server_name;
  // Distinct values give distinct connections to the same target (gRPC
  // otherwise shares one connection between channels with equal arguments).
  int connection_id = 0;
};

// A channel to options.target; connects lazily. InvalidArgument for an
// empty target or a CA file that is not a regular file or is over 16 MiB,
// NotFound if the CA file cannot be read.
absl::StatusOr<std::shared_ptr<grpc::Channel>> MakeChannel(
    const ChannelOptions& options);

}  // namespace mugl::client

#endif  // MUGL_CLIENT_CLI_CHANNEL_H_
