#include "client/loadgen/load_options.h"

#include "absl/status/status.h"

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
  return absl::OkStatus();
}

}  // namespace mugl::loadgen
