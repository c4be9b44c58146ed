// The mugl-server binary as a subprocess on 127.0.0.1 port 0: --help, and
// SIGTERM mid-stream (the stream completes, new calls are refused, the
// process exits 0), with a bounded wait and a kill of only the process the
// test started.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/time/clock.h"
#include "gtest/gtest.h"
#include "tests/integration/integration_support.h"
#include "tests/integration/server_process.h"
#include "tests/server/test_checkpoints.h"

namespace mugl::testing {
namespace {

TEST(ShutdownTest, HelpDocumentsTheFlags) {
  FILE* help =
      ::popen(absl::StrCat(kServerBinary, " --help 2>&1").c_str(), "r");
  ASSERT_NE(help, nullptr);
  std::string text;
  char buffer[4096];
  while (std::fgets(buffer, sizeof(buffer), help) != nullptr) text += buffer;
  ::pclose(help);
  for (const char* flag :
       {"--address", "--admin_address", "--metrics_port", "--checkpoint",
        "--checkpoint_dir", "--admin_token", "--admin_token_file", "--tls_cert",
        "--tls_key", "--max_count", "--max_batch_size", "--max_batch_delay_us",
        "--max_queued_motions", "--max_receive_message_bytes",
        "--max_connection_age_s", "--drain_timeout_s", "--model_threads"}) {
    EXPECT_TRUE(absl::StrContains(text, std::string(flag) + " ("))
        << flag << " missing from --help";
  }
}

TEST(ShutdownTest, SigtermMidStreamFinishesTheStreamAndExitsZero) {
  absl::StatusOr<std::string> path = RandomCheckpointFile("shutdown-v1", 71);
  ASSERT_TRUE(path.ok());
  // Slow generation (the plain decoder, one motion per model call) so that
  // the stream is still being generated when the signal comes.
  ServerProcess server({"--address=127.0.0.1:0", "--admin_address=127.0.0.1:0",
                        "--metrics_host=127.0.0.1", "--metrics_port=0",
                        "--checkpoint=" + *path, "--drain_timeout_s=120",
                        "--model_threads=1", "--decode_path=plain",
                        "--max_batch_size=1"});
  ASSERT_GT(server.pid(), 0);
  const std::string line = server.ReadLine();
  ASSERT_TRUE(absl::StartsWith(line, "mugl-server listening")) << line;
  const int port = PortFrom(line, "port");
  ASSERT_GT(port, 0) << line;

  auto stub = v1::MotionGenerator::NewStub(Connect(port));
  grpc::ClientContext context;
  // The drain (and the deadline) leave room for a loaded, sanitized run: the
  // call outlasted a 30 s drain under TSan beside a build.
  context.set_deadline(std::chrono::system_clock::now() +
                       std::chrono::seconds(180));
  // Upsampled: slower to generate, and about 37 MB, so flow control keeps
  // the call open until the client reads it.
  v1::GenerateRequest request = MakeRequest(19, 256, 3);
  request.set_upsample(true);
  auto reader = stub->Generate(&context, request);
  v1::Motion motion;
  ASSERT_TRUE(reader->Read(&motion));
  int received = 1;

  const int metrics_port = PortFrom(line, "metrics_port");
  absl::StatusOr<std::string> scrape = HttpGet(metrics_port, "/metrics");
  ASSERT_TRUE(scrape.ok()) << scrape.status();
  EXPECT_EQ(SampleValue(*scrape, "mugl_active_generate_calls"), 1);
  server.Signal(SIGTERM);
  // While draining, new calls are refused (or the port is already closed).
  absl::SleepFor(absl::Milliseconds(200));
  StreamResult refused =
      Generate(*stub, MakeRequest(0, 1, 1), absl::Seconds(5));
  EXPECT_EQ(refused.status.error_code(), grpc::StatusCode::UNAVAILABLE);

  while (reader->Read(&motion)) {
    EXPECT_EQ(motion.index(), received);
    ++received;
  }
  const grpc::Status status = reader->Finish();
  EXPECT_TRUE(status.ok()) << status.error_message();
  EXPECT_EQ(received, 256);
  EXPECT_EQ(server.Wait(absl::Seconds(30)), 0);
}

TEST(ShutdownTest, SigintWithoutCallsExitsZero) {
  ServerProcess server({"--address=127.0.0.1:0", "--admin_address=127.0.0.1:0",
                        "--metrics_port=-1"});
  const std::string line = server.ReadLine();
  ASSERT_TRUE(absl::StartsWith(line, "mugl-server listening")) << line;
  EXPECT_EQ(PortFrom(line, "metrics_port"), -1);
  server.Signal(SIGINT);
  EXPECT_EQ(server.Wait(absl::Seconds(30)), 0);
}

TEST(ShutdownTest, BadFlagsExitNonZero) {
  ServerProcess server({"--address=127.0.0.1:0", "--admin_address=127.0.0.1:0",
                        "--metrics_port=-1", "--checkpoint=/nonexistent.mugl"});
  EXPECT_EQ(server.ReadLine(), "");
  EXPECT_EQ(server.Wait(absl::Seconds(30)), 2);
}

}  // namespace
}  // namespace mugl::testing
