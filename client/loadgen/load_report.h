// The summary of a load run, as mugl-loadgen prints it: requests and motions
// per second, latency and time-to-first-motion percentiles, errors by status
// code, and the motion tally (expected, received, missing, duplicated,
// redelivered by retries, invalid), and, when the run names models or
// versions (--model, --model-versions), the calls per version selector and
// the versions that served them with two integrity counts; as a text table
// or as JSON with the same content (docs/client.md documents both). Also the
// per-request log
// (--record), one JSON object per line.
//
// Who may call it: mugl_loadgen_main.cc and tests. Pure functions over a
// finished LoadResult; thread-safe.
#ifndef MUGL_CLIENT_LOADGEN_LOAD_REPORT_H_
#define MUGL_CLIENT_LOADGEN_LOAD_REPORT_H_

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "client/loadgen/load_options.h"
#include "client/loadgen/load_runner.h"

namespace mugl::loadgen {

// Milliseconds, nearest-rank percentiles; all 0 when there are no samples.
struct LatencySummary {
  int64_t samples = 0;
  double mean = 0, p50 = 0, p90 = 0, p99 = 0, max = 0;
};

LatencySummary Summarize(std::vector<double> milliseconds);

// The calls that carried one --model-versions selector.
struct SelectorTally {
  std::string selector;  // "" = unpinned
  int64_t calls = 0;
  int64_t ok = 0;
  int64_t not_found = 0;
  int64_t other_failures = 0;
  // Valid motions received, by Motion.version.
  std::map<int64_t, int64_t> motions_by_version;
};

struct LoadReport {
  std::string mode;      // "closed" or "open"
  std::string protocol;  // "grpc", "http ndjson" or "http protobuf"
  int concurrency = 0;
  double rate = 0;  // asked for (open loop)
  int count = 0;    // motions per request
  std::vector<std::string> targets;
  double elapsed_seconds = 0;  // first start to last finish

  int64_t requests_started = 0;
  int64_t requests_ok = 0;
  int64_t requests_failed = 0;
  // Requests that needed more than one attempt, and the extra attempts.
  int64_t requests_retried = 0;
  int64_t retry_attempts = 0;
  int64_t requests_skipped = 0;  // open loop, client at max_in_flight

  double requests_per_second = 0;  // ok requests / elapsed
  double motions_per_second = 0;   // received motions / elapsed
  double offered_rate = 0;         // started requests / elapsed

  LatencySummary latency_ms;               // ok requests, from scheduled start
  LatencySummary time_to_first_motion_ms;  // requests with a motion

  int64_t motions_expected = 0;  // sum of count over started requests
  int64_t motions_received = 0;  // distinct (request, index)
  int64_t motions_missing = 0;
  int64_t motions_duplicated = 0;
  int64_t motions_redelivered = 0;
  int64_t motions_invalid = 0;

  // Final codes of failed requests, and codes of every failed attempt
  // (retried ones included), by name.
  std::map<std::string, int64_t> errors_by_code;
  std::map<std::string, int64_t> attempt_errors_by_code;
  std::map<std::string, int64_t> requests_by_model_version;
  // Requests per target index (first attempts).
  std::vector<int64_t> requests_by_target;

  // Model selection; reported only when `model_selection` (the run used
  // --model or --model-versions).
  bool model_selection = false;
  std::string model;  // --model; empty: the server's default
  std::vector<SelectorTally> selectors;
  // Pinned requests that ended NOT_FOUND with --allow-not-found: not
  // failed, and their motions are neither expected nor missing.
  int64_t requests_not_found_allowed = 0;
  // Requests one of whose attempts got motions of more than one (model,
  // version); requests pinned to a version number that got motions of
  // another version. A server serving versions correctly has both 0.
  int64_t mixed_version_calls = 0;
  int64_t pinned_mismatches = 0;

  // Every request OK (or an allowed NOT_FOUND), nothing missing, duplicated
  // or invalid, none skipped, no mixed-version call or pinned mismatch.
  bool clean() const;
};

LoadReport MakeReport(const LoadOptions& options, const LoadResult& result);

std::string ReportText(const LoadReport& report);
nlohmann::json ReportJson(const LoadReport& report);

// One line per request: {"number", "seed", "class_id", "count", "code",
// "attempts", "targets", "received", "missing_indices", "duplicated",
// "redelivered", "invalid", "latency_ms", "model_version"}, and with model
// selection also "model_version_selector", "motions_by_version" and
// "mixed_versions".
std::string RecordLines(const LoadOptions& options, const LoadResult& result);

}  // namespace mugl::loadgen

#endif  // MUGL_CLIENT_LOADGEN_LOAD_REPORT_H_
