// The whole mugl-server in one object, wired from its rooms: the models
// (models/: registry, repository watcher), the batcher (batching/), the call
// core both edges share (core/), the gRPC edge (grpc/: MotionGenerator,
// health, reflection; ModelAdmin on its own address), the HTTP edge (http/:
// the HTTP/JSON API and the playground, when asked for) and operations (ops/:
// metrics, served at /metrics by http/metrics_endpoint.h; logs). main.cc is a
// thin layer of flags and signals over it; integration tests start it
// in-process on port 0.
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
#include "server/batching/scheduler.h"
#include "server/core/serving_dependencies.h"
#include "server/core/task_pool.h"
#include "server/models/model_registry.h"
#include "server/models/repository_watcher.h"
#include "server/server_options.h"

namespace mugl::server {

class AdminService;
class CallAdmission;
class HealthState;
class HttpApi;
class HttpServer;
class MotionService;
class ServerMetrics;

class MuglServer {
 public:
  // Checks the options (ValidateServerOptions), starts listening (health
  // NOT_SERVING), then loads options.checkpoint_path if given, or polls the
  // model repository once (loading what it holds) and starts watching it.
  // Errors: bad options, an address that cannot be bound, TLS files
  // unreadable, the initial checkpoint fails to load, the repository cannot
  // be read. (Versions in the repository that fail to load are not errors:
  // they are FAILED in ListModels.)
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
  // The parts behind the edges: metrics, health, admission, registry,
  // watcher, scheduler.
  void BuildCore();
  absl::Status StartGrpc(const std::shared_ptr<grpc::ServerCredentials>& creds);
  absl::Status StartAdmin(
      const std::shared_ptr<grpc::ServerCredentials>& creds);
  absl::Status StartHttp();
  absl::Status StartMetrics();
  // The model(s) to serve at start: the checkpoint, or the repository's.
  absl::Status LoadInitialModels();
  void LogStarted() const;

  const ServerOptions options_;
  ServingDependencies serving_;
  std::unique_ptr<ServerMetrics> metrics_;
  std::unique_ptr<HealthState> health_;
  std::unique_ptr<CallAdmission> admission_;
  std::unique_ptr<ModelRegistry> registry_;
  std::unique_ptr<RepositoryWatcher> watcher_;
  std::unique_ptr<BatchScheduler> scheduler_;
  // Composes timelines; destroyed after the edges, before the scheduler.
  std::unique_ptr<TaskPool> background_;
  std::unique_ptr<MotionService> motion_service_;
  std::unique_ptr<AdminService> admin_service_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<grpc::Server> admin_server_;
  std::unique_ptr<HttpApi> http_api_;
  std::unique_ptr<HttpServer> http_;
  std::unique_ptr<HttpServer> metrics_http_;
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
