#include "client/cli/channel.h"

#include <cstdint>
#include <memory>
#include <string>
#include <utility>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "motion/file_io.h"

namespace mugl::client {
namespace {

// A CA bundle is a few hundred KiB.
constexpr uint64_t kMaxCaCertFileBytes = uint64_t{16} << 20;

}  // namespace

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
      absl::StatusOr<std::string> pem =
          ReadWholeFile(options.ca_cert_path, kMaxCaCertFileBytes);
      if (!pem.ok()) {
        // Not a regular file, or too large: the file is wrong, not missing.
        const absl::StatusCode code =
            pem.status().code() == absl::StatusCode::kInvalidArgument
                ? absl::StatusCode::kInvalidArgument
                : absl::StatusCode::kNotFound;
        return absl::Status(code, absl::StrCat("--ca-cert: cannot read \"",
                                               options.ca_cert_path, "\" (",
                                               pem.status().message(), ")"));
      }
      ssl.pem_root_certs = *std::move(pem);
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
