// The whole mugl-server in one object: the main gRPC server (MotionGenerator,
// health, reflection), the admin gRPC server (ModelAdmin) on its own address,
// the HTTP/JSON API (http_api.h) when asked for, the Prometheus /metrics
// endpoint, the model registry and the batch
// scheduler, wired together from ServerOptions. main.cc is a thin layer of
// flags and signals over it; integration tests start it in-process on port 0.
//
// Who may call it: main and tests. Thread-safe: Shutdown may be called from
// any thread (e.g. a signal-waiting thread), once or more.
#ifndef MUGL_SERVER_SERVER_H_
#define MUGL_SERVER_SERVER_H_

#include <grpcpp/grpcpp.h>

#include <memory>
#include <string>

#include "absl/status/statusor.h"
#include "absl/synchronization/mutex.h"
#include "absl/time/time.h"
#include "server/model_registry.h"
#include "server/repository_watcher.h"
#include "server/request_validation.h"
#include "server/scheduler.h"

namespace mugl::server {

class AdminService;
class CallAdmission;
class HealthState;
class HttpListener;
class MetricsHttpServer;
class MotionService;
class ServerMetrics;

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
  // Connections the HTTP API serves at once (each streaming call holds one).
  int http_threads = 64;
  // Request header fields the HTTP API accepts (more: 431).
  int http_max_header_count = 64;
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

class MuglServer {
 public:
  // Starts listening (health NOT_SERVING), then loads
  // options.checkpoint_path if given, or polls the model repository once
  // (loading what it holds) and starts watching it. Errors: the address
  // cannot be bound, TLS files unreadable, the initial checkpoint fails to
  // load, the repository cannot be read. (Versions in the repository that
  // fail to load are not errors: they are FAILED in ListModels.)
  static absl::StatusOr<std::unique_ptr<MuglServer>> Start(
      ServerOptions options);
  ~MuglServer();  // Shutdown(0) if not yet shut down
  MuglServer(const MuglServer&) = delete;
  MuglServer& operator=(const MuglServer&) = delete;

  int port() const { return port_; }
  int admin_port() const { return admin_port_; }
  int metrics_port() const { return metrics_port_; }  // -1 if disabled
  int http_port() const { return http_port_; }        // -1 if disabled
  ModelRegistry& registry() { return *registry_; }
  RepositoryWatcher& repository_watcher() { return *watcher_; }
  BatchScheduler& scheduler() { return *scheduler_; }

  // Graceful shutdown: health NOT_SERVING, new calls refused with
  // UNAVAILABLE, admitted Generate calls given up to `drain_timeout` to
  // finish, then the remaining ones cancelled and everything stopped.
  // Returns whether every admitted call finished in time. Later calls return
  // at once.
  bool Shutdown(absl::Duration drain_timeout);

 private:
  explicit MuglServer(ServerOptions options);
  absl::Status Init();

  const ServerOptions options_;
  std::unique_ptr<ServerMetrics> metrics_;
  std::unique_ptr<HealthState> health_;
  std::unique_ptr<CallAdmission> admission_;
  std::unique_ptr<ModelRegistry> registry_;
  std::unique_ptr<RepositoryWatcher> watcher_;
  std::unique_ptr<BatchScheduler> scheduler_;
  std::unique_ptr<MotionService> motion_service_;
  std::unique_ptr<AdminService> admin_service_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<grpc::Server> admin_server_;
  std::unique_ptr<HttpListener> http_;
  std::unique_ptr<MetricsHttpServer> metrics_http_;
  int port_ = 0;
  int http_port_ = -1;
  int admin_port_ = 0;
  int metrics_port_ = -1;

  absl::Mutex shutdown_mu_;
  bool shut_down_ ABSL_GUARDED_BY(shutdown_mu_) = false;
  bool drained_ ABSL_GUARDED_BY(shutdown_mu_) = true;
};

}  // namespace mugl::server

#endif  // MUGL_SERVER_SERVER_H_
