#include "server/server.h"

#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/health_check_service_interface.h>

#include <algorithm>
#include <exception>
#include <utility>

#include "absl/strings/str_cat.h"
#include "absl/time/clock.h"
#include "server/admin_service.h"
#include "server/call_admission.h"
#include "server/health_state.h"
#include "server/http_api.h"
#include "server/http_listener.h"
#include "server/log.h"
#include "server/metrics.h"
#include "server/metrics_http_server.h"
#include "server/motion_service.h"
#include "server/tls_credentials.h"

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
  if (options_.scheduler.max_batch_size < 1 ||
      options_.scheduler.max_queued_motions < 1 ||
      options_.scheduler.max_motions_ahead_per_call < 1 ||
      options_.scheduler.stall_timeout <= absl::ZeroDuration() ||
      options_.scheduler.max_batch_delay < absl::ZeroDuration() ||
      options_.limits.max_count < 1 || options_.max_receive_message_bytes < 1) {
    return absl::InvalidArgumentError(
        "max_batch_size, max_queued_motions, max_motions_ahead_per_call, "
        "stall_timeout_s, max_count and "
        "max_receive_message_bytes must be >= 1, max_batch_delay_us >= 0");
  }
  metrics_ = std::make_unique<ServerMetrics>(options_.scheduler.max_batch_size);
  health_ = std::make_unique<HealthState>();
  admission_ = std::make_unique<CallAdmission>(metrics_.get());
  if (!options_.model_repository.empty() && !options_.checkpoint_path.empty()) {
    return absl::InvalidArgumentError(
        "checkpoint, model_repository: give one or the other");
  }
  if (options_.registry.latest_versions < 1 ||
      options_.model_repository_poll_interval <= absl::ZeroDuration()) {
    return absl::InvalidArgumentError(
        "model_versions must be >= 1 and model_repository_poll_interval_s > 0");
  }
  if (!options_.registry.default_model.empty()) {
    if (absl::Status valid = ValidateModelName(options_.registry.default_model);
        !valid.ok()) {
      return absl::InvalidArgumentError(
          absl::StrCat("default_", valid.message()));
    }
  }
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

  absl::StatusOr<std::shared_ptr<grpc::ServerCredentials>> credentials =
      MakeServerCredentials(options_.tls_cert_path, options_.tls_key_path);
  if (!credentials.ok()) return credentials.status();

  grpc::EnableDefaultHealthCheckService(true);
  grpc::reflection::InitProtoReflectionServerBuilderPlugin();

  GenerateDependencies generate_deps;
  generate_deps.registry = registry_.get();
  generate_deps.scheduler = scheduler_.get();
  generate_deps.admission = admission_.get();
  generate_deps.metrics = metrics_.get();
  generate_deps.limits = options_.limits;
  motion_service_ = std::make_unique<MotionService>(generate_deps);
  {
    grpc::ServerBuilder builder;
    builder.AddListeningPort(options_.address, *credentials, &port_);
    builder.RegisterService(motion_service_.get());
    ApplyCommonOptions(options_, &builder);
    server_ = builder.BuildAndStart();
    if (server_ == nullptr || port_ == 0) {
      return absl::UnavailableError(
          absl::StrCat("address: cannot listen on \"", options_.address, "\""));
    }
  }
  health_->Attach(server_->GetHealthCheckService());

  AdminDependencies admin_deps;
  admin_deps.registry = registry_.get();
  admin_deps.admission = admission_.get();
  admin_deps.metrics = metrics_.get();
  admin_deps.admin_token = options_.admin_token;
  admin_deps.checkpoint_dir = options_.checkpoint_dir;
  admin_deps.watcher = watcher_.get();
  admin_service_ = std::make_unique<AdminService>(std::move(admin_deps));
  {
    grpc::ServerBuilder builder;
    builder.AddListeningPort(options_.admin_address, *credentials,
                             &admin_port_);
    builder.RegisterService(admin_service_.get());
    ApplyCommonOptions(options_, &builder);
    admin_server_ = builder.BuildAndStart();
    if (admin_server_ == nullptr || admin_port_ == 0) {
      return absl::UnavailableError(absl::StrCat(
          "admin_address: cannot listen on \"", options_.admin_address, "\""));
    }
  }

  if (!options_.http_address.empty()) {
    HttpApiDependencies http_deps;
    http_deps.generate = generate_deps;
    http_deps.health = health_.get();
    HttpListenerOptions http_options;
    http_options.name = "http_address";
    http_options.address = options_.http_address;
    http_options.tls_cert_path = options_.tls_cert_path;
    http_options.tls_key_path = options_.tls_key_path;
    http_options.threads = options_.http_threads;
    http_options.max_header_count = options_.http_max_header_count;
    http_options.max_body_bytes =
        static_cast<size_t>(options_.max_receive_message_bytes);
    // A reader that takes no bytes for the stall timeout is dropped, as a
    // gRPC reader is.
    http_options.write_timeout = options_.scheduler.stall_timeout;
    absl::StatusOr<std::unique_ptr<HttpListener>> http = HttpListener::Start(
        http_options, [&http_deps](httplib::Server& server) {
          InstallHttpApi(http_deps, server);
        });
    if (!http.ok()) return http.status();
    http_ = *std::move(http);
    http_port_ = http_->port();
  }

  if (!options_.metrics_address.empty()) {
    absl::StatusOr<std::unique_ptr<MetricsHttpServer>> metrics_http =
        MetricsHttpServer::Start(options_.metrics_address,
                                 metrics_->registry());
    if (!metrics_http.ok()) return metrics_http.status();
    metrics_http_ = std::move(*metrics_http);
    metrics_port_ = metrics_http_->port();
  }

  LogEvent(LogLevel::kInfo, "server_started",
           {{"address", options_.address},
            {"port", port_},
            {"admin_address", options_.admin_address},
            {"admin_port", admin_port_},
            {"metrics_port", metrics_port_},
            {"http_address", options_.http_address},
            {"http_port", http_port_},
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
  watcher_->Start();
  return absl::OkStatus();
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
  metrics_http_.reset();
  LogEvent(LogLevel::kInfo, "shutdown_finished",
           {{"drained", drained_},
            {"active_generate_calls", admission_ ? admission_->active() : 0},
            {"seconds", absl::ToDoubleSeconds(absl::Now() - start)}});
  return drained_;
}

MuglServer::~MuglServer() { Shutdown(absl::ZeroDuration()); }

}  // namespace mugl::server
