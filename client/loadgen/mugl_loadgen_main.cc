// mugl-loadgen: drives a mugl-server (or several, round robin) with
// Generate calls and reports throughput, latency, errors and the motion
// tally. docs/client.md describes every option and the report.
//
//   mugl-loadgen --target 127.0.0.1:50051 --concurrency 64 --duration 10
//   mugl-loadgen --rate 500 --requests 5000 --count 16 --json
//   mugl-loadgen --protocol http --http-framing protobuf -t 127.0.0.1:8080
//       --concurrency 16 --count 16 --duration 10
//   mugl-loadgen --model mugl --model-versions=,2,stable --allow-not-found
//       --concurrency 8 --duration 30 --json
#include <chrono>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "CLI/CLI.hpp"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "absl/time/clock.h"
#include "client/cli/channel.h"
#include "client/cli/exit_code.h"
#include "client/loadgen/grpc_transport.h"
#include "client/loadgen/http_actions.h"
#include "client/loadgen/http_transport.h"
#include "client/loadgen/load_options.h"
#include "client/loadgen/load_report.h"
#include "client/loadgen/load_runner.h"
#include "client/loadgen/request_plan.h"
#include "motion/class_lookup.h"
#include "mugl/v1/motion.grpc.pb.h"

namespace {

using mugl::loadgen::LoadOptions;

constexpr char kExitCodes[] =
    "Exit codes:\n"
    "  0  the run finished and its tally is clean (every request OK, no "
    "motion\n"
    "     missing, duplicated or invalid, no arrival skipped)\n"
    "  1  the run finished but the tally is not clean (see the report; with\n"
    "     --model-versions also a mixed-version call or a pinned mismatch)\n"
    "  2  bad command line\n"
    "  3  --class names no class of the server's model\n"
    "  4  a target cannot be reached, or cannot list its classes\n";

int Fail(int code, const std::string& message) {
  std::cerr << "mugl-loadgen: " << message << "\n";
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "mugl-loadgen: sends Generate calls to mugl-server replicas in a closed "
      "loop (--concurrency) or an open loop (--rate), for a bounded time or "
      "number of requests, and reports requests/s, motions/s, latency and "
      "time-to-first-motion percentiles, errors by status code and the "
      "motion tally. UNAVAILABLE calls (or --retry-codes) are retried on "
      "the next target (--retries)."};
  app.footer(kExitCodes);
  LoadOptions options;
  std::vector<std::string> targets;
  bool tls = false;
  std::string ca_cert, tls_server_name, class_text, frame = "camera";
  std::string record_path;
  bool json = false, quiet = false;
  double connect_timeout = 10;
  app.add_option("--target,-t", targets,
                 "host:port of a replica; repeat for several (round robin; "
                 "default localhost:50051)");
  app.add_option("--connections", options.connections_per_target,
                 "Connections per target (gRPC)")
      ->capture_default_str();
  app.add_option("--protocol", options.protocol,
                 "grpc, or http: POST /v1/motions:generate on each target's "
                 "HTTP listener (mugl-server --http_address), HTTP/1.1 "
                 "keep-alive")
      ->capture_default_str()
      ->check(CLI::IsMember({"grpc", "http"}));
  app.add_option("--http-framing", options.http_framing,
                 "HTTP responses as ndjson (each line checked, not parsed) or "
                 "protobuf (length-delimited Motion messages, parsed)")
      ->capture_default_str()
      ->check(CLI::IsMember({"ndjson", "protobuf"}));
  app.add_option("--http-workers", options.http_workers,
                 "HTTP: threads, each with one keep-alive connection per "
                 "target (the calls in flight at most); 0: the concurrency, "
                 "or min(--max-in-flight, 64) in an open loop")
      ->capture_default_str();
  app.add_flag("--tls", tls, "Speak TLS (system roots, or --ca-cert)");
  app.add_option("--ca-cert", ca_cert, "PEM roots to trust (implies --tls)");
  app.add_option("--tls-server-name", tls_server_name,
                 "Name the servers' certificates carry");
  app.add_option("--concurrency,-c", options.concurrency,
                 "Closed loop: calls kept in flight");
  app.add_option("--rate,-r", options.rate,
                 "Open loop: calls started per second, evenly spaced");
  app.add_option("--max-in-flight", options.max_in_flight,
                 "Open loop: arrivals beyond this many calls in flight are "
                 "skipped (and counted)")
      ->capture_default_str();
  app.add_option("--duration,-d", options.duration_seconds,
                 "Seconds to start calls for (then in-flight calls finish)");
  app.add_option("--requests,-n", options.requests,
                 "Requests to start at most");
  app.add_option("--warmup", options.warmup_seconds,
                 "Seconds of the same load first, not reported")
      ->capture_default_str();
  app.add_option("--count", options.count, "Motions per request")
      ->capture_default_str();
  app.add_option("--class", class_text,
                 "Fixed class (id or name) for every request; default: a "
                 "random class per request, drawn from --seed");
  app.add_option("--seed", options.plan_seed,
                 "Seed of the request plan (non-zero): request n's seed and "
                 "class are a function of (seed, n)")
      ->capture_default_str();
  app.add_option("--model", options.model,
                 "Model every request names (GenerateRequest.model); "
                 "default: the server's default model");
  std::string model_versions;
  CLI::Option* model_versions_option = app.add_option(
      "--model-versions", model_versions,
      "Comma-separated version selectors used round robin by request "
      "number: \"\" unpinned, a number pins that version, a label the "
      "version it names (e.g. --model-versions=,2,stable); the report "
      "counts calls and served versions per selector");
  app.add_flag("--allow-not-found", options.allow_not_found,
               "A pinned request that ends NOT_FOUND is counted, not a "
               "failure of the run (versions removed on purpose)");
  app.add_option("--viewpoint", options.viewpoint, "Camera of every request")
      ->capture_default_str();
  app.add_option("--frame", frame, "camera or y-up")
      ->capture_default_str()
      ->check(CLI::IsMember({"camera", "y-up"}));
  app.add_flag("--upsample", options.upsample, "Ask for 4x upsampling");
  app.add_flag("--rotations", options.rotations, "Ask for the rotations");
  app.add_option("--deadline", options.deadline_seconds,
                 "Deadline of each attempt, seconds")
      ->capture_default_str();
  app.add_option("--retries", options.retries,
                 "Retries of a call that ends with one of --retry-codes "
                 "(whole call, next target); other codes are never retried")
      ->capture_default_str();
  app.add_option("--retry-codes", options.retry_codes,
                 "gRPC codes that are retried, by name, comma-separated "
                 "(behind nginx add INTERNAL: a stream cut by a lost "
                 "upstream ends so)")
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--retry-backoff-ms", options.backoff_initial_ms,
                 "Backoff before the first retry; doubles per retry, times a "
                 "random factor in [0.5, 1)")
      ->capture_default_str();
  app.add_option("--retry-backoff-max-ms", options.backoff_max_ms,
                 "Longest backoff")
      ->capture_default_str();
  app.add_option("--connect-timeout", connect_timeout,
                 "Seconds to wait for each target's connection at start")
      ->capture_default_str();
  app.add_flag("--json", json, "Print the report as JSON");
  app.add_option("--record", record_path,
                 "Write one JSON line per request (seed, class, count, code, "
                 "attempts, missing indices...) to this file");
  app.add_flag("--quiet,-q", quiet, "No progress messages on stderr");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (!targets.empty()) options.targets = targets;
  if (model_versions_option->count() > 0) {
    options.model_versions = absl::StrSplit(model_versions, ',');
  }
  options.y_up = frame == "y-up";
  if (absl::Status valid = mugl::loadgen::ValidateLoadOptions(options);
      !valid.ok()) {
    return Fail(2, std::string(valid.message()));
  }

  const bool http = options.protocol == "http";
  if (http && (tls || !ca_cert.empty())) {
    return Fail(2, "--tls: not supported with --protocol http yet");
  }

  // gRPC: channels, connected before the clock starts.
  std::vector<std::vector<std::shared_ptr<grpc::Channel>>> channels;
  for (const std::string& target : options.targets) {
    if (http) break;
    std::vector<std::shared_ptr<grpc::Channel>> of_target;
    for (int c = 0; c < options.connections_per_target; ++c) {
      mugl::client::ChannelOptions channel_options;
      channel_options.target = target;
      channel_options.tls = tls;
      channel_options.ca_cert_path = ca_cert;
      channel_options.tls_server_name = tls_server_name;
      channel_options.connection_id =
          options.connections_per_target > 1 ? c + 1 : 0;
      absl::StatusOr<std::shared_ptr<grpc::Channel>> channel =
          mugl::client::MakeChannel(channel_options);
      if (!channel.ok())
        return Fail(2, std::string(channel.status().message()));
      const auto deadline = std::chrono::system_clock::now() +
                            std::chrono::milliseconds(
                                static_cast<int64_t>(connect_timeout * 1e3));
      if (!(*channel)->WaitForConnected(deadline)) {
        return Fail(4, absl::StrCat("cannot connect to ", target, " within ",
                                    connect_timeout,
                                    " s (is mugl-server running there?)"));
      }
      of_target.push_back(*channel);
    }
    channels.push_back(std::move(of_target));
  }

  // The classes, for random draws and --class names.
  std::vector<std::string> names;
  std::shared_ptr<mugl::loadgen::CallTransport> transport;
  if (http) {
    absl::StatusOr<std::vector<std::string>> fetched =
        mugl::loadgen::FetchActionNamesOverHttp(
            options.targets[0], options.model, absl::Seconds(connect_timeout));
    if (!fetched.ok()) return Fail(4, std::string(fetched.status().message()));
    names = *std::move(fetched);
    transport = std::make_shared<mugl::loadgen::HttpTransport>(
        options.targets,
        options.http_framing == "protobuf"
            ? mugl::loadgen::HttpFraming::kProtobuf
            : mugl::loadgen::HttpFraming::kNdjson,
        mugl::loadgen::HttpWorkers(options));
  } else {
    auto stub = mugl::v1::MotionGenerator::NewStub(channels[0][0]);
    mugl::v1::ListActionsResponse actions;
    grpc::ClientContext context;
    context.set_deadline(std::chrono::system_clock::now() +
                         std::chrono::seconds(10));
    mugl::v1::ListActionsRequest list_request;
    list_request.set_model(options.model);  // its default version's classes
    grpc::Status status = stub->ListActions(&context, list_request, &actions);
    if (!status.ok()) {
      return Fail(4, mugl::client::DescribeFailure("ListActions",
                                                   options.targets[0], status));
    }
    for (const auto& action : actions.actions()) {
      names.push_back(action.name());
    }
    transport = std::make_shared<mugl::loadgen::GrpcTransport>(channels);
  }
  mugl::ClassLookup classes(names);
  if (!class_text.empty()) {
    absl::StatusOr<int> id = classes.Resolve(class_text, "--class");
    if (!id.ok()) return Fail(3, std::string(id.status().message()));
    options.class_id = *id;
  }
  const mugl::loadgen::RequestPlan plan(options.plan_seed, options.class_id,
                                        classes.size(), options.count,
                                        options.viewpoint);

  if (options.warmup_seconds > 0) {
    if (!quiet) {
      std::cerr << "mugl-loadgen: warming up for " << options.warmup_seconds
                << " s\n";
    }
    LoadOptions warmup = options;
    warmup.requests = 0;
    warmup.duration_seconds = options.warmup_seconds;
    // Numbers far from the run's, so warm-up requests are other requests.
    mugl::loadgen::LoadRunner runner(warmup, transport, plan, int64_t{1} << 40);
    runner.Run();
  }
  if (!quiet) {
    std::cerr
        << "mugl-loadgen: running "
        << (options.concurrency > 0
                ? absl::StrCat("closed loop, concurrency ", options.concurrency)
                : absl::StrCat("open loop, ", options.rate, " requests/s"))
        << ", count " << options.count << ", "
        << (http ? absl::StrCat("HTTP ", options.http_framing) : "gRPC")
        << ", on " << absl::StrJoin(options.targets, " ") << "\n";
  }
  mugl::loadgen::LoadRunner runner(options, transport, plan);
  const mugl::loadgen::LoadResult result = runner.Run();
  const mugl::loadgen::LoadReport report =
      mugl::loadgen::MakeReport(options, result);
  if (!record_path.empty()) {
    std::ofstream out(record_path, std::ios::binary | std::ios::trunc);
    out << mugl::loadgen::RecordLines(options, result);
    if (!out) return Fail(1, "cannot write --record file " + record_path);
  }
  if (json) {
    std::cout << mugl::loadgen::ReportJson(report).dump(2) << "\n";
  } else {
    std::cout << mugl::loadgen::ReportText(report);
  }
  return report.clean() ? 0 : 1;
}
