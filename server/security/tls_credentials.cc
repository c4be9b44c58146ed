#include "server/security/tls_credentials.h"

#include <grpcpp/security/server_credentials.h>

#include <cstdint>
#include <utility>

#include "absl/strings/str_cat.h"
#include "motion/file_io.h"

namespace mugl::server {
namespace {

// A certificate chain or key is a few KiB; a CA bundle a few hundred.
constexpr uint64_t kMaxPemFileBytes = uint64_t{16} << 20;

absl::StatusOr<std::string> ReadPem(const std::string& flag,
                                    const std::string& path) {
  absl::StatusOr<std::string> content = ReadWholeFile(path, kMaxPemFileBytes);
  if (!content.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat(flag, ": cannot read a PEM file at \"", path, "\" (",
                     content.status().message(), ")"));
  }
  if (content->empty()) {
    return absl::InvalidArgumentError(
        absl::StrCat(flag, ": cannot read a PEM file at \"", path, "\""));
  }
  return *std::move(content);
}

}  // namespace

absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> MakeServerCredentials(
    const std::string& cert_path, const std::string& key_path) {
  if (cert_path.empty() && key_path.empty()) {
    return grpc::InsecureServerCredentials();
  }
  if (cert_path.empty() || key_path.empty()) {
    return absl::InvalidArgumentError(
        "tls_cert and tls_key: give both for TLS, or neither");
  }
  absl::StatusOr<std::string> cert = ReadPem("tls_cert", cert_path);
  if (!cert.ok()) return cert.status();
  absl::StatusOr<std::string> key = ReadPem("tls_key", key_path);
  if (!key.ok()) return key.status();
  grpc::SslServerCredentialsOptions options;
  options.pem_key_cert_pairs.push_back({*key, *cert});
  return grpc::SslServerCredentials(options);
}

}  // namespace mugl::server
