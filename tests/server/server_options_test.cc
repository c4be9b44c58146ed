// ValidateServerOptions: the one place mugl-server's options are checked.
// The defaults pass; each out-of-range or contradictory option is named by
// its flag; several are named together.
#include "server/server_options.h"

#include "absl/strings/match.h"
#include "gtest/gtest.h"

namespace mugl::server {
namespace {

void ExpectRefused(const ServerOptions& options, const char* flag) {
  const absl::Status status = ValidateServerOptions(options);
  EXPECT_EQ(status.code(), absl::StatusCode::kInvalidArgument) << flag;
  EXPECT_TRUE(absl::StrContains(status.message(), flag)) << status;
}

TEST(ServerOptionsTest, TheDefaultsPass) {
  EXPECT_TRUE(ValidateServerOptions(ServerOptions()).ok());
}

TEST(ServerOptionsTest, EachBadOptionIsNamedByItsFlag) {
  {
    ServerOptions o;
    o.scheduler.max_batch_size = 0;
    ExpectRefused(o, "max_batch_size");
  }
  {
    ServerOptions o;
    o.scheduler.max_motions_ahead_per_call = 0;
    ExpectRefused(o, "max_motions_ahead_per_call");
  }
  {
    ServerOptions o;
    o.scheduler.stall_timeout = absl::ZeroDuration();
    ExpectRefused(o, "stall_timeout_s");
  }
  {
    ServerOptions o;
    o.limits.max_count = 0;
    ExpectRefused(o, "max_count");
  }
  {
    ServerOptions o;
    o.http.threads = 0;
    ExpectRefused(o, "http_threads");
  }
  {
    ServerOptions o;
    o.http.request_timeout = absl::ZeroDuration();
    ExpectRefused(o, "http_request_timeout_s");
  }
  {
    ServerOptions o;
    o.http.max_connections = 0;
    ExpectRefused(o, "http_max_connections");
  }
  {
    ServerOptions o;
    o.registry.generator_options.num_threads = -1;
    ExpectRefused(o, "model_threads");
  }
  {
    ServerOptions o;
    o.checkpoint_path = "a.mugl";
    o.model_repository = "repo";
    ExpectRefused(o, "give one or the other");
  }
  {
    ServerOptions o;
    o.tls_cert_path = "cert.pem";
    ExpectRefused(o, "tls_cert, tls_key");
  }
  {
    ServerOptions o;
    o.registry.default_model = "no spaces allowed";
    ExpectRefused(o, "default_");
  }
}

TEST(ServerOptionsTest, SeveralBadOptionsAreNamedTogether) {
  ServerOptions o;
  o.scheduler.max_batch_size = 0;
  o.http.idle_timeout = absl::ZeroDuration();
  const absl::Status status = ValidateServerOptions(o);
  EXPECT_TRUE(absl::StrContains(status.message(), "max_batch_size")) << status;
  EXPECT_TRUE(absl::StrContains(status.message(), "http_idle_timeout_s"))
      << status;
}

}  // namespace
}  // namespace mugl::server
