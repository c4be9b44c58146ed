#include "client/cli/channel.h"

#include <fstream>
#include <memory>
#include <sstream>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"

namespace mugl::client {

absl::StatusOr<std::shared_ptr<grpc::Channel>> MakeChannel(
    const ChannelOptions& options) {
  if (options.target.empty()) {
    return absl::InvalidArgumentError("--target: empty address");
  }
  grpc::ChannelArguments args;
  // Motions with rotations and 4x upsampling reach ~0.4 MB; leave headroom.
  args.SetMaxReceiveMessageSize(64 * 1024 * 1024);
  if (options.connection_id != 0) {
    args.SetInt("mugl.connection_id", options.connection_id);
  }
  std::shared_ptr<grpc::ChannelCredentials> credentials;
  if (options.tls || !options.ca_cert_path.empty()) {
    grpc::SslCredentialsOptions ssl;
    if (!options.ca_cert_path.empty()) {
      std::ifstream in(options.ca_cert_path, std::ios::binary);
      if (!in) {
        return absl::NotFoundError(absl::StrCat("--ca-cert: cannot read \"",
                                                options.ca_cert_path, "\""));
      }
      std::stringstream pem;
      pem << in.rdbuf();
      ssl.pem_root_certs = pem.str();
    }
    if (!options.tls_server_name.empty()) {
      args.SetSslTargetNameOverride(options.tls_server_name);
    }
    credentials = grpc::SslCredentials(ssl);
  } else {
    credentials = grpc::InsecureChannelCredentials();
  }
  return grpc::CreateCustomChannel(options.target, credentials, args);
}

}  // namespace mugl::client
