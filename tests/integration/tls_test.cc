// TLS on every port (gRPC, admin, HTTP) with a self-signed certificate made
// by the test with the openssl command (skipped when it is missing).
#include <httplib.h>

#include <algorithm>
#include <cstdlib>

#include "absl/strings/str_cat.h"
#include "gtest/gtest.h"
#include "tests/integration/integration_support.h"
#include "tests/server/test_checkpoints.h"

namespace mugl::testing {
namespace {

class TlsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (std::system("openssl version > /dev/null 2>&1") != 0) {
      GTEST_SKIP() << "needs the openssl command";
    }
    dir_ = MakeTempDir();
    const std::string command = absl::StrCat(
        "openssl req -x509 -newkey rsa:2048 -nodes -days 1 -subj /CN=localhost"
        " -addext subjectAltName=DNS:localhost,IP:127.0.0.1 -keyout ",
        dir_, "/key.pem -out ", dir_, "/cert.pem > /dev/null 2>&1");
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
    absl::StatusOr<std::string> cert = ReadFileBytes(dir_ + "/cert.pem");
    ASSERT_TRUE(cert.ok());
    cert_ = *cert;
    absl::StatusOr<std::string> path = RandomCheckpointFile("tls-v1", 61);
    ASSERT_TRUE(path.ok());
    server::ServerOptions options = TestServerOptions(*path);
    options.tls_cert_path = dir_ + "/cert.pem";
    options.tls_key_path = dir_ + "/key.pem";
    options.admin_token = "tls-token";
    options.http_address = "127.0.0.1:0";
    options.http.threads = 2;
    server_ = StartServer(options);
    ASSERT_NE(server_, nullptr);
  }

  std::shared_ptr<grpc::Channel> TlsChannel(int port) {
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = cert_;
    grpc::ChannelArguments args;
    args.SetSslTargetNameOverride("localhost");
    return grpc::CreateCustomChannel(absl::StrCat("127.0.0.1:", port),
                                     grpc::SslCredentials(ssl), args);
  }

  std::string dir_, cert_;
  std::unique_ptr<server::MuglServer> server_;
};

TEST_F(TlsTest, BothPortsSpeakTls) {
  auto stub = v1::MotionGenerator::NewStub(TlsChannel(server_->port()));
  StreamResult result = Generate(*stub, MakeRequest(3, 2, 5));
  ASSERT_TRUE(result.status.ok()) << result.status.error_message();
  EXPECT_EQ(result.motions.size(), 2u);

  auto admin = v1::ModelAdmin::NewStub(TlsChannel(server_->admin_port()));
  grpc::ClientContext context;
  context.AddMetadata("authorization", "Bearer tls-token");
  v1::ModelInfo info;
  grpc::Status status =
      admin->GetModelInfo(&context, v1::GetModelInfoRequest(), &info);
  ASSERT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(info.model_version(), "tls-v1");
}

TEST_F(TlsTest, PlaintextClientsAreRefused) {
  for (int port : {server_->port(), server_->admin_port()}) {
    auto stub = v1::MotionGenerator::NewStub(Connect(port));
    StreamResult result =
        Generate(*stub, MakeRequest(3, 1, 5), absl::Seconds(5));
    EXPECT_EQ(result.status.error_code(), grpc::StatusCode::UNAVAILABLE)
        << result.status.error_message();
  }
}

TEST_F(TlsTest, TheHttpPortSpeaksHttpsOnly) {
  httplib::SSLClient https("127.0.0.1", server_->http_port());
  https.set_ca_cert_path((dir_ + "/cert.pem").c_str());
  https.enable_server_certificate_verification(true);
  https.set_read_timeout(30, 0);
  httplib::Result res =
      https.Post("/v1/motions:generate", "{\"classId\":3,\"count\":2}",
                 "application/json");
  ASSERT_TRUE(res) << httplib::to_string(res.error());
  EXPECT_EQ(res->status, 200) << res->body;
  EXPECT_EQ(std::count(res->body.begin(), res->body.end(), '\n'), 2);

  // A client that does not trust the certificate is refused, and plain HTTP
  // gets no answer.
  httplib::SSLClient untrusting("127.0.0.1", server_->http_port());
  untrusting.enable_server_certificate_verification(true);
  untrusting.set_ca_cert_path("/nonexistent.pem");
  EXPECT_FALSE(untrusting.Get("/healthz"));
  httplib::Client plain("127.0.0.1", server_->http_port());
  plain.set_read_timeout(5, 0);
  httplib::Result plain_res = plain.Get("/healthz");
  EXPECT_TRUE(!plain_res || plain_res->status != 200);
}

TEST_F(TlsTest, HalfAConfigurationIsAnError) {
  server::ServerOptions options = TestServerOptions("");
  options.tls_cert_path = dir_ + "/cert.pem";
  absl::StatusOr<std::unique_ptr<server::MuglServer>> server =
      server::MuglServer::Start(options);
  EXPECT_EQ(server.status().code(), absl::StatusCode::kInvalidArgument);
  options.tls_key_path = dir_ + "/missing.pem";
  server = server::MuglServer::Start(options);
  EXPECT_EQ(server.status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace mugl::testing
