#include "server/server_options.h"

#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "motion/model_repository_layout.h"

namespace mugl::server {

absl::Status ValidateServerOptions(const ServerOptions& options) {
  std::vector<std::string> wrong;
  auto check = [&wrong](bool ok, const char* what) {
    if (!ok) wrong.push_back(what);
  };
  const SchedulerOptions& s = options.scheduler;
  check(s.max_batch_size >= 1, "max_batch_size must be >= 1");
  check(s.max_queued_motions >= 1, "max_queued_motions must be >= 1");
  check(s.max_motions_ahead_per_call >= 1,
        "max_motions_ahead_per_call must be >= 1");
  check(s.stall_timeout > absl::ZeroDuration(), "stall_timeout_s must be > 0");
  check(s.max_batch_delay >= absl::ZeroDuration(),
        "max_batch_delay_us must be >= 0");
  check(options.limits.max_count >= 1, "max_count must be >= 1");
  check(options.limits.max_timeline_segments >= 1,
        "max_timeline_segments must be >= 1");
  check(options.limits.max_timeline_seconds > 0 &&
            options.limits.max_timeline_seconds <= 3600,
        "max_timeline_seconds must be in (0, 3600]");
  check(options.max_receive_message_bytes >= 1,
        "max_receive_message_bytes must be >= 1");
  check(options.registry.latest_versions >= 1, "model_versions must be >= 1");
  check(options.model_repository_poll_interval > absl::ZeroDuration(),
        "model_repository_poll_interval_s must be > 0");
  check(options.registry.generator_options.num_threads >= 0,
        "model_threads must be >= 0");
  check(options.model_repository.empty() || options.checkpoint_path.empty(),
        "checkpoint, model_repository: give one or the other");
  check(options.tls_cert_path.empty() == options.tls_key_path.empty(),
        "tls_cert, tls_key: give both or neither");
  check(options.drain_linger >= absl::ZeroDuration(),
        "drain_linger_ms must be >= 0");
  const HttpEdgeOptions& h = options.http;
  check(h.threads >= 1, "http_threads must be >= 1");
  check(h.request_timeout > absl::ZeroDuration(),
        "http_request_timeout_s must be > 0");
  check(h.idle_timeout > absl::ZeroDuration(),
        "http_idle_timeout_s must be > 0");
  check(h.max_connections >= 1, "http_max_connections must be >= 1");
  check(h.max_header_count >= 1, "http_max_header_count must be >= 1");
  if (!options.registry.default_model.empty()) {
    if (absl::Status valid = ValidateModelName(options.registry.default_model);
        !valid.ok()) {
      wrong.push_back(absl::StrCat("default_", valid.message()));
    }
  }
  if (wrong.empty()) return absl::OkStatus();
  return absl::InvalidArgumentError(absl::StrJoin(wrong, "; "));
}

}  // namespace mugl::server
