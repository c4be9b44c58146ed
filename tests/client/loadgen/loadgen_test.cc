// Runs the built mugl-loadgen briefly against an in-process mugl-server on
// 127.0.0.1 and checks its counts against the server's own Prometheus
// metrics, scraped over HTTP; then kills one of two mugl-server processes
// mid-load and checks that the calls it cut were retried on the other, with
// no motion lost or duplicated. The same runs over HTTP (--protocol http,
// both framings) against the server's HTTP listener.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "absl/strings/strip.h"
#include "absl/time/clock.h"
#include "server/server.h"
#include "tests/client/cli/client_test_support.h"

namespace mugl::testing {
namespace {

using ::mugl::server::MuglServer;
using ::mugl::server::ServerOptions;

const std::map<std::string, std::string> kGenerateOk = {
    {"service", "mugl.v1.MotionGenerator"},
    {"method", "Generate"},
    {"code", "OK"}};

class LoadgenTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(NewTempDir("mugl-loadgen-test-"));
    checkpoint_ = new std::string(*dir_ + "/random-v1.mugl");
    ASSERT_TRUE(WriteRandomCheckpoint(*checkpoint_, "v1", 1).ok());
    ServerOptions options;
    options.address = "127.0.0.1:0";
    options.admin_address = "127.0.0.1:0";
    options.metrics_address = "127.0.0.1:0";
    options.http_address = "127.0.0.1:0";
    options.checkpoint_path = *checkpoint_;
    auto server = MuglServer::Start(options);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = server->release();
  }
  static void TearDownTestSuite() {
    delete server_;
    server_ = nullptr;
  }

  static std::string Scrape() {
    absl::StatusOr<std::string> body =
        HttpGet(server_->metrics_port(), "/metrics");
    EXPECT_TRUE(body.ok()) << body.status();
    return body.ok() ? *body : "";
  }

  // Runs mugl-loadgen --json with `args`; returns its report.
  static nlohmann::json Loadgen(std::vector<std::string> args,
                                int want_exit = 0, bool http = false) {
    std::vector<std::string> argv = {
        BuiltTool("client/loadgen/mugl-loadgen"), "--target",
        absl::StrCat("127.0.0.1:",
                     http ? server_->http_port() : server_->port()),
        "--json", "--quiet"};
    if (http) {
      argv.push_back("--protocol");
      argv.push_back("http");
    }
    argv.insert(argv.end(), args.begin(), args.end());
    CommandResult result = RunCommand(argv);
    EXPECT_EQ(result.exit_code, want_exit) << result.err << result.out;
    if (want_exit != 0 && want_exit != 1) return nlohmann::json::object();
    try {
      return nlohmann::json::parse(result.out);
    } catch (const std::exception& e) {
      ADD_FAILURE() << "not JSON: " << result.out << result.err;
      return nlohmann::json::object();
    }
  }

  // Waits until the server has recorded `ok_calls` more OK Generate calls
  // than in `before` (its metrics are updated as each call's OnDone runs,
  // which may be just after the client has its status).
  static std::string ScrapeAfter(const std::string& before, double ok_calls) {
    const double base = MetricValue(before, "mugl_requests_total", kGenerateOk);
    std::string after;
    const absl::Time deadline = absl::Now() + absl::Seconds(10);
    do {
      after = Scrape();
      if (MetricValue(after, "mugl_requests_total", kGenerateOk) - base >=
          ok_calls) {
        break;
      }
      absl::SleepFor(absl::Milliseconds(20));
    } while (absl::Now() < deadline);
    return after;
  }

  static void ExpectCountsMatchMetrics(const nlohmann::json& report,
                                       const std::string& before,
                                       const std::string& after) {
    const double ok = report["requests"]["ok"].get<double>();
    EXPECT_EQ(MetricValue(after, "mugl_requests_total", kGenerateOk) -
                  MetricValue(before, "mugl_requests_total", kGenerateOk),
              ok);
    // No other Generate outcome happened.
    EXPECT_EQ(
        MetricValue(after, "mugl_requests_total", {{"method", "Generate"}}) -
            MetricValue(before, "mugl_requests_total",
                        {{"method", "Generate"}}),
        ok);
    EXPECT_EQ(MetricValue(after, "mugl_motions_generated_total") -
                  MetricValue(before, "mugl_motions_generated_total"),
              report["motions"]["received"].get<double>());
  }

  static std::string* dir_;
  static std::string* checkpoint_;
  static MuglServer* server_;
};

std::string* LoadgenTest::dir_ = nullptr;
std::string* LoadgenTest::checkpoint_ = nullptr;
MuglServer* LoadgenTest::server_ = nullptr;

TEST_F(LoadgenTest, ClosedLoopCountsMatchTheServersMetrics) {
  const std::string before = Scrape();
  const std::string record = *dir_ + "/closed.jsonl";
  nlohmann::json report = Loadgen({"--concurrency", "8", "--requests", "200",
                                   "--count", "2", "--record", record});
  const std::string after = ScrapeAfter(before, 200);
  EXPECT_EQ(report["mode"], "closed");
  EXPECT_EQ(report["requests"]["started"], 200);
  EXPECT_EQ(report["requests"]["ok"], 200);
  EXPECT_EQ(report["requests"]["failed"], 0);
  EXPECT_EQ(report["motions"]["expected"], 400);
  EXPECT_EQ(report["motions"]["received"], 400);
  EXPECT_EQ(report["motions"]["missing"], 0);
  EXPECT_EQ(report["motions"]["duplicated"], 0);
  EXPECT_EQ(report["motions"]["invalid"], 0);
  EXPECT_TRUE(report["clean"].get<bool>());
  EXPECT_GT(report["requests_per_second"].get<double>(), 0);
  EXPECT_GT(report["latency_ms"]["p50"].get<double>(), 0);
  EXPECT_LE(report["latency_ms"]["p50"].get<double>(),
            report["latency_ms"]["p99"].get<double>());
  EXPECT_LE(report["time_to_first_motion_ms"]["p50"].get<double>(),
            report["latency_ms"]["max"].get<double>());
  EXPECT_EQ(report["requests_by_model_version"]["v1"], 200);
  ExpectCountsMatchMetrics(report, before, after);

  // One line per request, with explicit non-zero seeds.
  absl::StatusOr<std::string> lines = ReadWholeFile(record);
  ASSERT_TRUE(lines.ok());
  int n = 0;
  for (absl::string_view line :
       absl::StrSplit(*lines, '\n', absl::SkipEmpty())) {
    nlohmann::json request = nlohmann::json::parse(line);
    EXPECT_NE(request["seed"].get<uint64_t>(), 0u);
    EXPECT_EQ(request["code"], "OK");
    EXPECT_EQ(request["received"], 2);
    EXPECT_TRUE(request["missing_indices"].empty());
    ++n;
  }
  EXPECT_EQ(n, 200);
}

TEST_F(LoadgenTest, OpenLoopCountsMatchTheServersMetrics) {
  const std::string before = Scrape();
  nlohmann::json report =
      Loadgen({"--rate", "100", "--duration", "1.5", "--class", "class_019"});
  const double ok = report["requests"]["ok"].get<double>();
  const std::string after = ScrapeAfter(before, ok);
  EXPECT_EQ(report["mode"], "open");
  EXPECT_EQ(report["requests"]["started"], 150);
  EXPECT_EQ(ok, 150);
  EXPECT_EQ(report["motions"]["received"], 150);
  EXPECT_TRUE(report["clean"].get<bool>());
  ExpectCountsMatchMetrics(report, before, after);
}

TEST_F(LoadgenTest, BadOptionsAndUnknownClasses) {
  // Unbounded runs are refused.
  Loadgen({"--concurrency", "2"}, 2);
  // Closed and open loop at once.
  Loadgen({"--concurrency", "2", "--rate", "5", "--requests", "3"}, 2);
  // Retry codes must be gRPC code names, OK excluded.
  Loadgen({"--concurrency", "1", "--requests", "1", "--retry-codes",
           "UNAVAILABLE,BOGUS"},
          2);
  Loadgen({"--concurrency", "1", "--requests", "1", "--retry-codes", "OK"}, 2);
  std::vector<std::string> argv = {BuiltTool("client/loadgen/mugl-loadgen"),
                                   "--target",
                                   absl::StrCat("127.0.0.1:", server_->port()),
                                   "--concurrency",
                                   "1",
                                   "--requests",
                                   "1",
                                   "--class",
                                   "clas_001"};
  CommandResult unknown = RunCommand(argv);
  EXPECT_EQ(unknown.exit_code, 3);
  EXPECT_NE(unknown.err.find("class_001"), std::string::npos) << unknown.err;
  CommandResult down =
      RunCommand({BuiltTool("client/loadgen/mugl-loadgen"), "--target",
                  absl::StrCat("127.0.0.1:", UnusedPort()), "--concurrency",
                  "1", "--requests", "1", "--connect-timeout", "1"});
  EXPECT_EQ(down.exit_code, 4) << down.err;
}

TEST_F(LoadgenTest, HttpRunsInBothFramingsCountLikeTheServersMetrics) {
  const std::map<std::string, std::string> http_generate_ok = {
      {"protocol", "http"}, {"method", "Generate"}, {"code", "OK"}};
  for (const std::string framing : {"ndjson", "protobuf"}) {
    SCOPED_TRACE(framing);
    const std::string before = Scrape();
    nlohmann::json report =
        Loadgen({"--http-framing", framing, "--concurrency", "4", "--requests",
                 "40", "--count", "3", "--warmup", "0.2"},
                0, /*http=*/true);
    const std::string after = ScrapeAfter(before, 40);
    EXPECT_EQ(report["protocol"], "http " + framing);
    EXPECT_EQ(report["mode"], "closed");
    EXPECT_EQ(report["requests"]["started"], 40);
    EXPECT_EQ(report["requests"]["ok"], 40);
    EXPECT_EQ(report["requests"]["failed"], 0);
    EXPECT_EQ(report["motions"]["expected"], 120);
    EXPECT_EQ(report["motions"]["received"], 120);
    EXPECT_EQ(report["motions"]["missing"], 0);
    EXPECT_EQ(report["motions"]["duplicated"], 0);
    EXPECT_EQ(report["motions"]["invalid"], 0);
    EXPECT_TRUE(report["clean"].get<bool>());
    EXPECT_GT(report["latency_ms"]["p50"].get<double>(), 0);
    EXPECT_LE(report["time_to_first_motion_ms"]["p50"].get<double>(),
              report["latency_ms"]["max"].get<double>());
    // The model version is read from each motion (NDJSON: a line's tail).
    EXPECT_EQ(report["requests_by_model_version"]["v1"], 40);
    // The warm-up's calls are in the metrics too; the run's 40 at least, and
    // the motions the server generated for HTTP calls are the ones received
    // plus the warm-up's (which the report leaves out).
    EXPECT_GE(MetricValue(after, "mugl_requests_total", http_generate_ok) -
                  MetricValue(before, "mugl_requests_total", http_generate_ok),
              40);
    // Nothing went over gRPC, and no HTTP call ended otherwise than OK.
    EXPECT_EQ(MetricValue(after, "mugl_requests_total",
                          {{"protocol", "grpc"}, {"method", "Generate"}}),
              MetricValue(before, "mugl_requests_total",
                          {{"protocol", "grpc"}, {"method", "Generate"}}));
    EXPECT_EQ(MetricValue(after, "mugl_requests_total",
                          {{"protocol", "http"}, {"method", "Generate"}}) -
                  MetricValue(before, "mugl_requests_total",
                              {{"protocol", "http"}, {"method", "Generate"}}),
              MetricValue(after, "mugl_requests_total", http_generate_ok) -
                  MetricValue(before, "mugl_requests_total", http_generate_ok));
  }
  // Without a warm-up the server's counts equal the report's exactly.
  const std::string before = Scrape();
  nlohmann::json report =
      Loadgen({"--http-framing", "protobuf", "--rate", "100", "--duration",
               "0.5", "--count", "2", "--class", "class_019"},
              0, /*http=*/true);
  const std::string after = ScrapeAfter(before, 50);
  EXPECT_EQ(report["mode"], "open");
  EXPECT_EQ(report["requests"]["ok"], 50);
  EXPECT_EQ(report["motions"]["received"], 100);
  EXPECT_TRUE(report["clean"].get<bool>());
  EXPECT_EQ(MetricValue(after, "mugl_requests_total", http_generate_ok) -
                MetricValue(before, "mugl_requests_total", http_generate_ok),
            50);
  EXPECT_EQ(MetricValue(after, "mugl_motions_generated_total") -
                MetricValue(before, "mugl_motions_generated_total"),
            100);
}

TEST_F(LoadgenTest, RefusedHttpRequestsAreCountedWithTheirCode) {
  // count 300 is beyond the server's limit (256): HTTP 400, whose error
  // object says INVALID_ARGUMENT; not a retry code, so one attempt each.
  for (const std::string framing : {"ndjson", "protobuf"}) {
    SCOPED_TRACE(framing);
    nlohmann::json report = Loadgen({"--http-framing", framing, "--concurrency",
                                     "2", "--requests", "6", "--count", "300"},
                                    1, /*http=*/true);
    EXPECT_EQ(report["requests"]["started"], 6);
    EXPECT_EQ(report["requests"]["ok"], 0);
    EXPECT_EQ(report["requests"]["failed"], 6);
    EXPECT_EQ(report["requests"]["retried"], 0);
    EXPECT_EQ(report["errors_by_code"]["INVALID_ARGUMENT"], 6) << report;
    EXPECT_EQ(report["errors_by_code"].size(), 1u) << report;
    EXPECT_EQ(report["motions"]["received"], 0);
    EXPECT_EQ(report["motions"]["missing"], 1800);
    EXPECT_FALSE(report["clean"].get<bool>());
  }
  // An HTTP target nobody listens on: exit 4, as for gRPC.
  CommandResult down = RunCommand(
      {BuiltTool("client/loadgen/mugl-loadgen"), "--protocol", "http",
       "--target", absl::StrCat("127.0.0.1:", UnusedPort()), "--concurrency",
       "1", "--requests", "1", "--connect-timeout", "1"});
  EXPECT_EQ(down.exit_code, 4) << down.err;
  // Framings are checked.
  Loadgen({"--protocol", "http", "--http-framing", "sse", "--concurrency", "1",
           "--requests", "1"},
          2);
}

// Pinned and unpinned calls mixed round robin (--model-versions), over gRPC
// and both HTTP framings: the server serves its --checkpoint as model
// "mugl" version 1, so "" and "1" get version 1 and "99" is NOT_FOUND,
// which fails the run unless --allow-not-found.
TEST_F(LoadgenTest, PinnedAndUnpinnedCallsAreTalliedPerSelector) {
  const std::vector<std::string> mix = {"--concurrency",
                                        "3",
                                        "--requests",
                                        "9",
                                        "--count",
                                        "2",
                                        "--class",
                                        "3",
                                        "--model",
                                        "mugl",
                                        "--model-versions=,1,99"};
  for (const std::string protocol : {"grpc", "ndjson", "protobuf"}) {
    SCOPED_TRACE(protocol);
    const bool http = protocol != "grpc";
    std::vector<std::string> args = mix;
    if (http) args.insert(args.end(), {"--http-framing", protocol});
    nlohmann::json report = Loadgen(args, 1, http);
    ASSERT_TRUE(report.contains("selectors")) << report;
    ASSERT_EQ(report["selectors"].size(), 3u) << report;
    EXPECT_EQ(report["model"], "mugl");
    for (int s = 0; s < 2; ++s) {
      const nlohmann::json& tally = report["selectors"][s];
      EXPECT_EQ(tally["calls"], 3) << tally;
      EXPECT_EQ(tally["ok"], 3) << tally;
      EXPECT_EQ(tally["not_found"], 0) << tally;
      EXPECT_EQ(tally["motions_by_version"], nlohmann::json({{"1", 6}}))
          << tally;
    }
    EXPECT_EQ(report["selectors"][0]["selector"], "");
    EXPECT_EQ(report["selectors"][1]["selector"], "1");
    EXPECT_EQ(report["selectors"][2]["selector"], "99");
    EXPECT_EQ(report["selectors"][2]["calls"], 3);
    EXPECT_EQ(report["selectors"][2]["not_found"], 3);
    EXPECT_EQ(report["selectors"][2]["other_failures"], 0);
    EXPECT_EQ(report["mixed_version_calls"], 0);
    EXPECT_EQ(report["pinned_mismatches"], 0);
    EXPECT_EQ(report["requests"]["failed"], 3);
    EXPECT_FALSE(report["clean"].get<bool>());

    args.push_back("--allow-not-found");
    report = Loadgen(args, 0, http);
    EXPECT_EQ(report["requests"]["ok"], 6);
    EXPECT_EQ(report["requests"]["failed"], 0);
    EXPECT_EQ(report["requests"]["not_found_allowed"], 3);
    EXPECT_EQ(report["motions"]["expected"], 12);
    EXPECT_EQ(report["motions"]["missing"], 0);
    EXPECT_TRUE(report["clean"].get<bool>()) << report;
  }
  // The classes are listed from the named model, over gRPC and over HTTP
  // (GET /v1/actions?model=...): an unknown model stops the run before it
  // starts (exit 4), naming the model.
  for (const bool http : {false, true}) {
    SCOPED_TRACE(http ? "http" : "grpc");
    std::vector<std::string> args = {
        BuiltTool("client/loadgen/mugl-loadgen"),
        "--target",
        absl::StrCat("127.0.0.1:",
                     http ? server_->http_port() : server_->port()),
        "--concurrency",
        "1",
        "--requests",
        "1",
        "--model",
        "nope"};
    if (http) args.insert(args.end(), {"--protocol", "http"});
    CommandResult unknown = RunCommand(args);
    EXPECT_EQ(unknown.exit_code, 4) << unknown.err;
    EXPECT_NE(unknown.err.find("nope"), std::string::npos) << unknown.err;
  }
  // Model names are checked.
  Loadgen({"--concurrency", "1", "--requests", "1", "--model", "bad name"}, 2);
}

// Without the new flags the report has no model-selection fields.
TEST_F(LoadgenTest, ReportIsUnchangedWithoutModelFlags) {
  nlohmann::json report =
      Loadgen({"--concurrency", "1", "--requests", "2", "--count", "1"});
  EXPECT_FALSE(report.contains("selectors"));
  EXPECT_FALSE(report.contains("mixed_version_calls"));
  EXPECT_FALSE(report.contains("pinned_mismatches"));
  EXPECT_FALSE(report["requests"].contains("not_found_allowed"));
  EXPECT_TRUE(report["clean"].get<bool>());
}

// Two mugl-server processes; one is killed (SIGKILL) while the load runs.
TEST_F(LoadgenTest, CallsCutByAKilledReplicaAreRetriedElsewhere) {
  std::vector<Subprocess> servers;
  std::vector<std::string> targets;
  std::vector<int> metrics_ports;
  for (int i = 0; i < 2; ++i) {
    Subprocess server = StartSubprocess(
        {BuiltTool("server/mugl-server"), "--checkpoint=" + *checkpoint_,
         "--address=127.0.0.1:0", "--admin_address=127.0.0.1:0",
         "--metrics_host=127.0.0.1", "--metrics_port=0",
         "--max_batch_delay_us=20000"});
    const std::string line =
        ReadLineStartingWith(server, "mugl-server listening port=", 60);
    ASSERT_FALSE(line.empty()) << "mugl-server " << i << " did not start";
    // "mugl-server listening port=P admin_port=A metrics_port=M"
    int port = 0, metrics_port = 0;
    for (absl::string_view field : absl::StrSplit(line, ' ')) {
      if (absl::ConsumePrefix(&field, "port=")) {
        ASSERT_TRUE(absl::SimpleAtoi(field, &port));
      } else if (absl::ConsumePrefix(&field, "metrics_port=")) {
        ASSERT_TRUE(absl::SimpleAtoi(field, &metrics_port));
      }
    }
    targets.push_back(absl::StrCat("127.0.0.1:", port));
    metrics_ports.push_back(metrics_port);
    servers.push_back(server);
  }
  Subprocess loadgen =
      StartSubprocess({BuiltTool("client/loadgen/mugl-loadgen"), "--target",
                       targets[0], "--target", targets[1], "--concurrency",
                       "16", "--count", "8", "--duration", "4", "--retries",
                       "3", "--connect-timeout", "60", "--json", "--quiet"});
  // Kill replica 0 once it has finished some calls (the load is running)
  // and while it has more in flight.
  const absl::Time give_up = absl::Now() + absl::Seconds(60);
  while (absl::Now() < give_up) {
    absl::StatusOr<std::string> metrics = HttpGet(metrics_ports[0], "/metrics");
    if (metrics.ok() &&
        MetricValue(*metrics, "mugl_requests_total", kGenerateOk) >= 20) {
      break;
    }
    absl::SleepFor(absl::Milliseconds(50));
  }
  kill(servers[0].pid, SIGKILL);
  waitpid(servers[0].pid, nullptr, 0);

  std::string out;
  char buffer[4096];
  ssize_t n;
  while ((n = read(loadgen.stdout_fd, buffer, sizeof(buffer))) > 0) {
    out.append(buffer, n);
  }
  int status = 0;
  waitpid(loadgen.pid, &status, 0);
  kill(servers[1].pid, SIGTERM);
  waitpid(servers[1].pid, nullptr, 0);

  nlohmann::json report = nlohmann::json::parse(out);
  EXPECT_EQ(WEXITSTATUS(status), 0) << out;
  EXPECT_TRUE(report["clean"].get<bool>()) << out;
  EXPECT_GT(report["requests"]["retried"].get<int>(), 0) << out;
  EXPECT_GT(report["attempt_errors_by_code"]["UNAVAILABLE"].get<int>(), 0);
  EXPECT_EQ(report["requests"]["failed"], 0);
  EXPECT_EQ(report["motions"]["received"], report["motions"]["expected"]);
  EXPECT_EQ(report["motions"]["duplicated"], 0);
  EXPECT_EQ(report["motions"]["missing"], 0);
}

}  // namespace
}  // namespace mugl::testing
