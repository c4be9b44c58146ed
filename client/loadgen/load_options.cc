#include "client/loadgen/load_options.h"

#include <algorithm>

#include "absl/status/status.h"
#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "client/cli/exit_code.h"
#include "motion/model_repository_layout.h"

namespace mugl::loadgen {

absl::Status ValidateLoadOptions(const LoadOptions& o) {
  if (o.targets.empty()) {
    return absl::InvalidArgumentError("--target: give at least one");
  }
  for (const std::string& target : o.targets) {
    if (target.empty()) return absl::InvalidArgumentError("--target: empty");
  }
  if (o.connections_per_target < 1) {
    return absl::InvalidArgumentError("--connections: must be >= 1");
  }
  if (o.protocol != "grpc" && o.protocol != "http") {
    return absl::InvalidArgumentError("--protocol: grpc or http");
  }
  if (o.http_framing != "ndjson" && o.http_framing != "protobuf") {
    return absl::InvalidArgumentError("--http-framing: ndjson or protobuf");
  }
  if (o.http_workers < 0) {
    return absl::InvalidArgumentError("--http-workers: must be >= 0");
  }
  if ((o.concurrency > 0) == (o.rate > 0)) {
    return absl::InvalidArgumentError(
        "--concurrency / --rate: give exactly one (closed or open loop)");
  }
  if (o.concurrency < 0 || o.rate < 0) {
    return absl::InvalidArgumentError(
        "--concurrency / --rate: must be positive");
  }
  if (o.max_in_flight < 1) {
    return absl::InvalidArgumentError("--max-in-flight: must be >= 1");
  }
  if (o.duration_seconds <= 0 && o.requests <= 0) {
    return absl::InvalidArgumentError(
        "--duration / --requests: give at least one (runs are bounded)");
  }
  if (o.duration_seconds < 0 || o.requests < 0 || o.warmup_seconds < 0) {
    return absl::InvalidArgumentError(
        "--duration, --requests, --warmup: must not be negative");
  }
  if (o.count < 1) return absl::InvalidArgumentError("--count: must be >= 1");
  if (o.plan_seed == 0) {
    return absl::InvalidArgumentError(
        "--seed: must be non-zero (request seeds are explicit)");
  }
  if (o.deadline_seconds <= 0) {
    return absl::InvalidArgumentError("--deadline: must be positive");
  }
  if (o.retries < 0 || o.backoff_initial_ms < 0 ||
      o.backoff_max_ms < o.backoff_initial_ms) {
    return absl::InvalidArgumentError(
        "--retries, --retry-backoff-ms, --retry-backoff-max-ms: must be >= 0, "
        "max >= initial");
  }
  for (const std::string& name : o.retry_codes) {
    absl::StatusOr<grpc::StatusCode> code = ParseRetryCode(name);
    if (!code.ok()) return code.status();
  }
  if (!o.model.empty()) {
    if (absl::Status valid = ValidateModelName(o.model); !valid.ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat("--model: ", valid.message()));
    }
  }
  for (const std::string& selector : o.model_versions) {
    if (selector.size() > static_cast<size_t>(kMaxModelNameBytes)) {
      return absl::InvalidArgumentError(
          absl::StrCat("--model-versions: a selector is at most ",
                       kMaxModelNameBytes, " bytes"));
    }
  }
  return absl::OkStatus();
}

bool UsesModelSelection(const LoadOptions& o) {
  return !o.model.empty() || !o.model_versions.empty();
}

std::vector<std::string> EffectiveSelectors(const LoadOptions& o) {
  if (!o.model_versions.empty()) return o.model_versions;
  if (!o.model.empty()) return {""};
  return {};
}

int SelectorIndexOfRequest(const LoadOptions& o, int64_t number) {
  if (!UsesModelSelection(o)) return -1;
  const int64_t size = o.model_versions.empty()
                           ? 1
                           : static_cast<int64_t>(o.model_versions.size());
  return static_cast<int>(((number % size) + size) % size);
}

std::string SelectorOfRequest(const LoadOptions& o, int64_t number) {
  if (o.model_versions.empty()) return "";
  return o.model_versions[SelectorIndexOfRequest(o, number)];
}

int HttpWorkers(const LoadOptions& o) {
  if (o.http_workers > 0) return o.http_workers;
  return o.concurrency > 0 ? o.concurrency : std::min(o.max_in_flight, 64);
}

absl::StatusOr<grpc::StatusCode> ParseRetryCode(absl::string_view name) {
  const std::string upper = absl::AsciiStrToUpper(name);
  for (int value = 1; value <= grpc::StatusCode::UNAUTHENTICATED; ++value) {
    const auto code = static_cast<grpc::StatusCode>(value);
    if (client::StatusCodeName(code) == upper) return code;
  }
  return absl::InvalidArgumentError(absl::StrCat(
      "--retry-codes: \"", name,
      "\" is not a gRPC status code name other than OK (e.g. UNAVAILABLE, "
      "INTERNAL, RESOURCE_EXHAUSTED)"));
}

}  // namespace mugl::loadgen
