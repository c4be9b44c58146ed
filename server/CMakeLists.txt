# The serving library (services, scheduler, registry, reactor, metrics) and
# the mugl-server executable. Builds on mugl_model and mugl_motion, never on
# mugl_train; no LibTorch header is included here: the model is reached
# through model/generator.h's plain C++ types (docs/architecture.md).
find_package(prometheus-cpp CONFIG REQUIRED GLOBAL)
# cpp-httplib (Debian's libcpp-httplib-dev: a shared library built with
# OpenSSL, zlib and brotli; its pkg-config file carries the matching defines).
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)

# GET /'s page, embedded at build time: defines ${MUGL_PLAYGROUND_PAGE_CC}.
include(playground/playground_page.cmake)

add_library(mugl_server STATIC
  admin_service.cc           # ModelAdmin: LoadCheckpoint, token checks
  bearer_token.cc            # the admin token, compared in constant time
  call_admission.cc          # admission of Generate calls, the drain
  checkpoint_path_policy.cc  # which paths the admin service may load
  generate_call_state.cc     # a Generate call's states and legal moves
  generate_reactor.cc        # one streaming Generate call
  generation_request.cc      # a GenerateRequest -> a scheduler job
  health_state.cc            # grpc.health.v1 serving states
  http_api.cc                # the HTTP/JSON API's routes
  http_export.cc             # POST /v1/motions:export
  http_json.cc               # protobuf JSON for HTTP bodies
  http_listener.cc           # an HTTP listener on cpp-httplib
  http_motion_framing.cc     # NDJSON, SSE and binary motion frames
  http_motion_stream.cc      # one HTTP Generate call and the scheduler
  http_request.cc            # reading request bodies, answering errors
  http_status.cc             # gRPC codes -> HTTP statuses, error JSON
  job_queue.cc               # the batcher's jobs and their accounting
  log.cc                     # structured one-line events on stderr
  metrics.cc                 # the Prometheus metrics
  metrics_http_server.cc     # GET /metrics
  model_registry.cc          # the served model versions, loads and unloads
  model_selection.cc         # request selectors -> a model version
  model_version_state.cc     # a version's states and legal transitions
  repository_watcher.cc      # polls the model repository, applies the policy
  version_policy.cc          # which versions to serve (latest N + labelled)
  ${MUGL_PLAYGROUND_PAGE_CC}  # GET /: the playground page (generated)
  motion_service.cc          # MotionGenerator: Generate, ListActions, ...
  proto_conversion.cc        # model results -> the public messages
  request_validation.cc      # GenerateRequest against model and limits
  scheduler.cc               # the dynamic batcher
  server.cc                  # the whole server in one object
  status_util.cc             # absl::Status -> grpc::Status, in one place
  tls_credentials.cc         # TLS credentials of the ports
)
target_include_directories(mugl_server PUBLIC ${PROJECT_SOURCE_DIR})
mugl_target_warnings(mugl_server)
target_link_libraries(mugl_server PUBLIC
  mugl_proto mugl_model mugl_motion mugl_export
  gRPC::grpc++ gRPC::grpc++_reflection
  prometheus-cpp::core PkgConfig::CPP_HTTPLIB nlohmann_json::nlohmann_json
  absl::status absl::statusor absl::strings absl::str_format absl::time
  absl::synchronization absl::flat_hash_map absl::random_random
  Threads::Threads)

add_executable(mugl-server main.cc)
mugl_target_warnings(mugl-server)
target_link_libraries(mugl-server PRIVATE mugl_server absl::flags
                      absl::flags_parse absl::flags_usage)
