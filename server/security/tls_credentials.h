// The transport credentials of the server's ports: TLS from a PEM certificate
// chain and private key when both are given, plaintext when neither is.
//
// Who may call it: the server at start-up. Stateless; thread-safe.
#ifndef MUGL_SERVER_SECURITY_TLS_CREDENTIALS_H_
#define MUGL_SERVER_SECURITY_TLS_CREDENTIALS_H_

#include <grpcpp/security/server_credentials.h>

#include <memory>
#include <string>

#include "absl/status/statusor.h"

namespace mugl::server {

// INVALID_ARGUMENT if only one of the paths is given or a file cannot be
// read (missing, not a regular file, over 16 MiB) or is empty.
absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(
    const std::string& cert_path, const std::string& key_path);

}  // namespace mugl::server

#endif  // MUGL_SERVER_SECURITY_TLS_CREDENTIALS_H_
