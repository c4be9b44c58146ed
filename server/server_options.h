// Everything mugl-server can be told (main.cc fills it from flags, tests
// directly), and the one place where the options are checked
// (ValidateServerOptions), before anything starts.
//
// Who may call it: main, the server, tests. Plain values.
#ifndef MUGL_SERVER_SERVER_OPTIONS_H_
#define MUGL_SERVER_SERVER_OPTIONS_H_

#include <string>

#include "absl/status/status.h"
#include "absl/time/time.h"
#include "server/batching/scheduler.h"
#include "server/core/request_validation.h"
#include "server/models/model_registry.h"

namespace mugl::server {

struct HttpEdgeOptions {
  // I/O threads serving every HTTP connection (not one per connection).
  int threads = 2;
  // A request's head and body must arrive within this of its first byte
  // (of the accept, for a connection's first request): else 408.
  absl::Duration request_timeout = absl::Seconds(10);
  // An idle keep-alive connection is closed after this.
  absl::Duration idle_timeout = absl::Seconds(5);
  // Open connections; beyond, a new one gets 503 and is closed.
  int max_connections = 10000;
  // Request header fields accepted (more: 431).
  int max_header_count = 64;
};

struct ServerOptions {
  // host:port of the MotionGenerator service; port 0 picks a free one.
  std::string address = "0.0.0.0:50051";
  // host:port of the ModelAdmin service (keep it on loopback or a private
  // network); port 0 picks a free one.
  std::string admin_address = "127.0.0.1:50052";
  // host:port of the HTTP /metrics endpoint; port 0 picks; empty disables.
  std::string metrics_address = "0.0.0.0:9464";
  // host:port of the HTTP/JSON API and the playground; port 0 picks; empty
  // (the default) disables. HTTPS with the TLS files below when set.
  std::string http_address;
  HttpEdgeOptions http;
  // A native checkpoint to load at start; empty: start without a model
  // (NOT_SERVING) until ModelAdmin.LoadCheckpoint.
  std::string checkpoint_path;
  // When set, LoadCheckpoint only loads files inside this directory.
  std::string checkpoint_dir;
  // A model repository (DIR/<model>/<version>/, repository_watcher.h) to
  // serve and watch instead of checkpoint_path (give one or the other).
  // registry.default_model and registry.latest_versions apply to it.
  std::string model_repository;
  absl::Duration model_repository_poll_interval = absl::Seconds(5);
  // When set, ModelAdmin calls need "authorization: Bearer <admin_token>".
  std::string admin_token;
  // PEM files; both set: TLS on the main, the admin and the HTTP port.
  std::string tls_cert_path;
  std::string tls_key_path;
  RequestLimits limits;
  SchedulerOptions scheduler;
  // Largest request message accepted (larger: RESOURCE_EXHAUSTED; an HTTP
  // body larger than this: 413).
  int max_receive_message_bytes = 64 * 1024;
  // Connections are closed (with GOAWAY) after this age, so clients behind
  // a load balancer rebalance; zero: never.
  absl::Duration max_connection_age = absl::ZeroDuration();
  absl::Duration max_connection_age_grace = absl::Seconds(30);
  // In a graceful Shutdown, how long connections stay open after the last
  // admitted call finished, so clients read what is still in flight.
  absl::Duration drain_linger = absl::Seconds(1);
  ModelRegistryOptions registry;
};

// InvalidArgument naming the option (by its flag's name) that is out of
// range or contradicts another.
absl::Status ValidateServerOptions(const ServerOptions& options);

}  // namespace mugl::server

#endif  // MUGL_SERVER_SERVER_OPTIONS_H_
