#include "server/server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>

#include <algorithm>
#include <exception>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "server/core/call_admission.h"
#include "server/grpc/admin_service.h"
#include "server/grpc/health_state.h"
#include "server/grpc/motion_service.h"
#include "server/http/http_api.h"
#include "server/http/http_server.h"
#include "server/http/metrics_endpoint.h"
#include "server/ops/log.h"
#include "server/ops/metrics.h"
#include "server/security/tls_credentials.h"

namespace mugl::server {
namespace {

void ApplyCommonOptions(const ServerOptions& options,
                        grpc::ServerBuilder* builder) {
  builder->SetMaxReceiveMessageSize(options.max_receive_message_bytes);
  if (options.max_connection_age > absl::ZeroDuration()) {
    builder->AddChannelArgument(GRPC_ARG_MAX_CONNECTION_AGE_MS,
                                static_cast<int>(absl::ToInt64Milliseconds(
                                    options.max_connection_age)));
    builder->AddChannelArgument(GRPC_ARG_MAX_CONNECTION_AGE_GRACE_MS,
                                static_cast<int>(absl::ToInt64Milliseconds(
                                    options.max_connection_age_grace)));
  }
}

}  // namespace

MuglServer::MuglServer(ServerOptions options) : options_(std::move(options)) {}

absl::StatusOr<std::unique_ptr<MuglServer>> MuglServer::Start(
    ServerOptions options) {
  if (absl::Status valid = ValidateServerOptions(options); !valid.ok()) {
    LogEvent(LogLevel::kError, "server_start_failed",
             {{"error", valid.ToString()}});
    return valid;
  }
  std::unique_ptr<MuglServer> server(new MuglServer(std::move(options)));
  if (absl::Status status = server->Init(); !status.ok()) {
    // The reason first, then the shutdown of whatever had started.
    LogEvent(LogLevel::kError, "server_start_failed",
             {{"error", status.ToString()}});
    server->Shutdown(absl::ZeroDuration());
    return status;
  }
  return server;
}

absl::Status MuglServer::Init() {
  BuildCore();
  absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> credentials =
      MakeServerCredentials(options_.tls_cert_path, options_.tls_key_path);
  if (!credentials.ok()) return credentials.status();
  if (absl::Status s = StartGrpc(*credentials); !s.ok()) return s;
  if (absl::Status s = StartAdmin(*credentials); !s.ok()) return s;
  if (absl::Status s = StartHttp(); !s.ok()) return s;
  if (absl::Status s = StartMetrics(); !s.ok()) return s;
  LogStarted();
  if (absl::Status s = LoadInitialModels(); !s.ok()) return s;
  watcher_->Start();
  return absl::OkStatus();
}

void MuglServer::BuildCore() {
  metrics_ = std::make_unique<ServerMetrics>(options_.scheduler.max_batch_size);
  health_ = std::make_unique<HealthState>();
  admission_ = std::make_unique<CallAdmission>(metrics_.get());
  ModelRegistryOptions registry_options = options_.registry;
  HealthState* health = health_.get();
  auto user_on_available = registry_options.on_available;
  registry_options.on_available =
      [health, user_on_available](const LoadedModel& model) {
        health->SetModelLoaded();
        if (user_on_available) user_on_available(model);
      };
  registry_ = std::make_unique<ModelRegistry>(std::move(registry_options),
                                              metrics_.get());
  RepositoryWatcherOptions watcher_options;
  watcher_options.root = options_.model_repository;
  watcher_options.poll_interval = options_.model_repository_poll_interval;
  watcher_options.latest_versions = options_.registry.latest_versions;
  watcher_ = std::make_unique<RepositoryWatcher>(std::move(watcher_options),
                                                 registry_.get());
  scheduler_ =
      std::make_unique<BatchScheduler>(options_.scheduler, metrics_.get());
  serving_.registry = registry_.get();
  serving_.scheduler = scheduler_.get();
  serving_.admission = admission_.get();
  serving_.metrics = metrics_.get();
  // Timeline composition: a few milliseconds a timeline, off the gRPC, HTTP
  // and delivery threads.
  background_ = std::make_unique<TaskPool>(2);
  serving_.background = background_.get();
  serving_.limits = options_.limits;
}

absl::Status MuglServer::StartGrpc(
    const std::shared_ptr<grpc::ServerCredentials>& credentials) {
  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();
  motion_service_ = std::make_unique<MotionService>(serving_);
  grpc::ServerBuilder builder;
  builder.AddListeningPort(options_.address, credentials, &port_);
  builder.RegisterService(motion_service_.get());
  ApplyCommonOptions(options_, &builder);
  server_ = builder.BuildAndStart();
  if (server_ == nullptr || port_ == 0) {
    return absl::UnavailableError(
        absl::StrCat("address: cannot listen on \"", options_.address, "\""));
  }
  health_->Attach(server_->GetHealthCheckService());
  return absl::OkStatus();
}

absl::Status MuglServer::StartAdmin(
    const std::shared_ptr<grpc::ServerCredentials>& credentials) {
  AdminDependencies admin_deps;
  admin_deps.registry = registry_.get();
  admin_deps.admission = admission_.get();
  admin_deps.metrics = metrics_.get();
  admin_deps.admin_token = options_.admin_token;
  admin_deps.checkpoint_dir = options_.checkpoint_dir;
  admin_deps.watcher = watcher_.get();
  admin_service_ = std::make_unique<AdminService>(std::move(admin_deps));
  grpc::ServerBuilder builder;
  builder.AddListeningPort(options_.admin_address, credentials, &admin_port_);
  builder.RegisterService(admin_service_.get());
  ApplyCommonOptions(options_, &builder);
  admin_server_ = builder.BuildAndStart();
  if (admin_server_ == nullptr || admin_port_ == 0) {
    return absl::UnavailableError(absl::StrCat(
        "admin_address: cannot listen on \"", options_.admin_address, "\""));
  }
  return absl::OkStatus();
}

absl::Status MuglServer::StartHttp() {
  if (options_.http_address.empty()) return absl::OkStatus();
  http_api_ = std::make_unique<HttpApi>(serving_);
  HttpServerOptions http_options;
  http_options.name = "http";
  http_options.address = options_.http_address;
  http_options.tls_cert_path = options_.tls_cert_path;
  http_options.tls_key_path = options_.tls_key_path;
  http_options.io_threads = options_.http.threads;
  http_options.request_timeout = options_.http.request_timeout;
  http_options.idle_timeout = options_.http.idle_timeout;
  http_options.max_connections = options_.http.max_connections;
  http_options.max_header_count = options_.http.max_header_count;
  http_options.max_body_bytes =
      static_cast<size_t>(options_.max_receive_message_bytes);
  // A reader that takes no bytes for the stall timeout is dropped, as a
  // gRPC reader is.
  http_options.write_timeout = options_.scheduler.stall_timeout;
  http_options.metrics = metrics_.get();
  absl::StatusOr<std::unique_ptr<HttpServer>> http =
      HttpServer::Start(http_options, http_api_->Routes());
  if (!http.ok()) {
    return absl::Status(
        http.status().code(),
        absl::StrCat("http_address: ", http.status().message()));
  }
  http_ = *std::move(http);
  http_port_ = http_->port();
  return absl::OkStatus();
}

absl::Status MuglServer::StartMetrics() {
  if (options_.metrics_address.empty()) return absl::OkStatus();
  absl::StatusOr<std::unique_ptr<HttpServer>> metrics_http =
      StartMetricsEndpoint(options_.metrics_address, metrics_->registry(),
                           metrics_.get());
  if (!metrics_http.ok()) return metrics_http.status();
  metrics_http_ = *std::move(metrics_http);
  metrics_port_ = metrics_http_->port();
  return absl::OkStatus();
}

absl::Status MuglServer::LoadInitialModels() {
  if (!options_.checkpoint_path.empty()) {
    absl::StatusOr<std::shared_ptr<const LoadedModel>> model =
        registry_->Load(options_.checkpoint_path);
    if (!model.ok()) return model.status();
  }
  if (!options_.model_repository.empty()) {
    if (absl::Status polled = watcher_->PollNow(); !polled.ok()) {
      return absl::FailedPreconditionError(
          absl::StrCat("model_repository: ", polled.message()));
    }
  }
  return absl::OkStatus();
}

void MuglServer::LogStarted() const {
  LogEvent(LogLevel::kInfo, "server_started",
           {{"address", options_.address},
            {"port", port_},
            {"admin_address", options_.admin_address},
            {"admin_port", admin_port_},
            {"metrics_port", metrics_port_},
            {"http_address", options_.http_address},
            {"http_port", http_port_},
            {"http_threads", options_.http.threads},
            {"http_max_connections", options_.http.max_connections},
            {"http_request_timeout_s",
             absl::ToDoubleSeconds(options_.http.request_timeout)},
            {"tls", !options_.tls_cert_path.empty()},
            {"admin_token", !options_.admin_token.empty()},
            {"checkpoint_dir", options_.checkpoint_dir},
            {"model_repository", options_.model_repository},
            {"max_batch_size", options_.scheduler.max_batch_size},
            {"max_batch_delay_us",
             absl::ToInt64Microseconds(options_.scheduler.max_batch_delay)},
            {"max_queued_motions", options_.scheduler.max_queued_motions},
            {"max_motions_ahead_per_call",
             options_.scheduler.max_motions_ahead_per_call},
            {"stall_timeout_s",
             absl::ToDoubleSeconds(options_.scheduler.stall_timeout)},
            {"max_count", options_.limits.max_count}});
}

bool MuglServer::Shutdown(absl::Duration drain_timeout) {
  absl::MutexLock lock(&shutdown_mu_);
  if (shut_down_) return drained_;
  shut_down_ = true;
  const absl::Time start = absl::Now();
  const int active_at_start = admission_ ? admission_->active() : 0;
  LogEvent(LogLevel::kInfo, "shutdown_started",
           {{"drain_timeout_s", absl::ToDoubleSeconds(drain_timeout)},
            {"active_generate_calls", active_at_start}});
  if (health_) health_->SetDraining();
  if (admission_) {
    admission_->StartDraining();
    drained_ = admission_->WaitUntilIdle(start + drain_timeout);
  }
  // A call is done for gRPC once its last bytes are handed to the transport,
  // not once the client has read them; closing the connections at once can
  // reset them (TCP RST) and lose those bytes. Linger before closing.
  if (drain_timeout > absl::ZeroDuration()) {
    absl::SleepFor(std::min(options_.drain_linger, drain_timeout));
  }
  // Whatever is still running is cancelled now; reactors finish on cancel.
  const absl::Time cancel_at = absl::Now() + absl::Milliseconds(100);
  if (server_) server_->Shutdown(absl::ToChronoTime(cancel_at));
  if (admin_server_) admin_server_->Shutdown(absl::ToChronoTime(cancel_at));
  if (watcher_) watcher_->Stop();
  if (scheduler_) scheduler_->Stop();
  // HTTP streams still running end with the scheduler (UNAVAILABLE); the
  // listener then joins its threads.
  if (http_) http_->Stop();
  if (server_) server_->Wait();
  if (admin_server_) admin_server_->Wait();
  if (metrics_http_) metrics_http_->Stop();
  LogEvent(LogLevel::kInfo, "shutdown_finished",
           {{"drained", drained_},
            {"active_generate_calls", admission_ ? admission_->active() : 0},
            {"seconds", absl::ToDoubleSeconds(absl::Now() - start)}});
  return drained_;
}

MuglServer::~MuglServer() { Shutdown(absl::ZeroDuration()); }

}  // namespace mugl::server
