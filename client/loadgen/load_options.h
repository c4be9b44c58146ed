// What one mugl-loadgen run does: where it sends Generate calls, how many
// and how fast (closed or open loop, always bounded by a duration or a
// request count), what each request asks for, and the retry policy.
//
// Plain value type filled by the command line (mugl_loadgen_main.cc) or by
// tests; read by LoadRunner. Not synchronised.
#ifndef MUGL_CLIENT_LOADGEN_LOAD_OPTIONS_H_
#define MUGL_CLIENT_LOADGEN_LOAD_OPTIONS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "grpcpp/support/status.h"

namespace mugl::loadgen {

struct LoadOptions {
  // host:port of each replica; requests go round robin, retries to the
  // next one.
  std::vector<std::string> targets = {"localhost:50051"};
  // Connections (channels) per target; calls are spread over them (gRPC).
  int connections_per_target = 1;

  // "grpc": MotionGenerator.Generate; "http": POST /v1/motions:generate on
  // the targets' HTTP listeners (mugl-server --http_address), with the
  // response framed as "ndjson" or "protobuf" (http_framing).
  std::string protocol = "grpc";
  std::string http_framing = "ndjson";
  // HTTP: worker threads, each with one keep-alive connection per target,
  // so at most this many calls in flight. 0: the concurrency (closed loop),
  // or min(max_in_flight, 64) (open loop).
  int http_workers = 0;

  // Closed loop: `concurrency` calls always in flight, each started when
  // another finishes. Open loop: `rate` calls started per second at fixed
  // intervals whatever the responses do (latency is measured from each
  // call's scheduled start). Exactly one of the two is positive.
  int concurrency = 0;
  double rate = 0;
  // Open loop only: arrivals while this many requests are in flight are
  // skipped (counted, not sent), so an overloaded server cannot make the
  // client grow without bound.
  int max_in_flight = 4096;

  // Bounds: stop starting requests after `duration_seconds` or `requests`
  // requests, whichever comes first (at least one must be positive); calls
  // in flight then finish.
  double duration_seconds = 0;
  int64_t requests = 0;
  // A first phase of this length with the same load whose results are
  // dropped (connections, the server's first batches).
  double warmup_seconds = 0;

  // What each request asks for. class_id < 0: a random class per request.
  int count = 1;
  int class_id = -1;
  int viewpoint = 0;
  bool y_up = false;
  bool upsample = false;
  bool rotations = false;
  // Which model the requests name (GenerateRequest.model); empty: the
  // server's default model.
  std::string model;
  // GenerateRequest.model_version selectors used round robin by request
  // number: request n carries model_versions[n % size] ("" = unpinned, a
  // number pins that version, a label the version it names). Empty: no
  // selector on any request.
  std::vector<std::string> model_versions;
  // A NOT_FOUND on a pinned request (non-empty selector) is counted but is
  // not a failure of the run (a rollout removes versions on purpose).
  bool allow_not_found = false;

  // Seeds the request plan (each request's seed and random class); same
  // plan seed, same requests. Non-zero.
  uint64_t plan_seed = 1;

  // Per attempt, seconds.
  double deadline_seconds = 10;
  // Retry policy: a call that ends with one of `retry_codes` (before or
  // after some motions arrived) is sent again, whole, to the next target, up
  // to `retries` more times, after a backoff of min(backoff_max,
  // backoff_initial * 2^(attempt-1)) times a random factor in [0.5, 1).
  // Other codes are not retried. Codes by name (as grpc::StatusCode
  // spells them); behind nginx a stream cut by a lost upstream ends
  // INTERNAL, so such setups add it (deploy/README.md, "Draining").
  int retries = 3;
  std::vector<std::string> retry_codes = {"UNAVAILABLE"};
  double backoff_initial_ms = 50;
  double backoff_max_ms = 1000;
};

// InvalidArgument naming the option (as spelled on the command line) that
// breaks a rule above.
absl::Status ValidateLoadOptions(const LoadOptions& options);

// Whether the run names models or versions (--model or --model-versions):
// only then do the requests carry selectors and does the report have its
// per-selector section.
bool UsesModelSelection(const LoadOptions& options);

// The selectors of `options`' requests: model_versions, or {""} when only
// --model is given; empty when UsesModelSelection is false.
std::vector<std::string> EffectiveSelectors(const LoadOptions& options);

// The selector request `number` carries ("" when none).
std::string SelectorOfRequest(const LoadOptions& options, int64_t number);
// Its index into EffectiveSelectors(options), or -1 without selection.
int SelectorIndexOfRequest(const LoadOptions& options, int64_t number);

// The HTTP workers `options` asks for (http_workers, or its default).
int HttpWorkers(const LoadOptions& options);

// The code a --retry-codes name stands for (case-insensitive), or
// InvalidArgument; OK is not a retry code.
absl::StatusOr<grpc::StatusCode> ParseRetryCode(absl::string_view name);

}  // namespace mugl::loadgen

#endif  // MUGL_CLIENT_LOADGEN_LOAD_OPTIONS_H_
