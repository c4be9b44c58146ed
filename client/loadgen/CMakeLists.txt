# mugl-loadgen and mugl_loadgen, the library it is made of (options, request
# plan, the callback-API call, the runner, the report), shared with tests.
# Builds on mugl_motion (class names), the gRPC basics of client/cli and
# cpp-httplib's client (--protocol http): no LibTorch, so that it starts at
# once.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)
add_library(mugl_loadgen STATIC
  generate_call.cc   # one Generate attempt on the callback API
  grpc_transport.cc  # attempts over gRPC, spread over the channels
  http_actions.cc    # the class names over HTTP (GET /v1/actions)
  http_call.cc       # one attempt over HTTP, its stream split as it arrives
  http_transport.cc  # attempts over HTTP/1.1 keep-alive worker connections
  load_options.cc    # what a run does, checked
  load_report.cc     # the run's summary and JSON report
  load_runner.cc     # closed- and open-loop driving
  request_plan.cc    # the run's requests from the plan seed
  request_record.cc  # what happened to one request
  timer_queue.cc     # callbacks at given times (open loop)
)
target_include_directories(mugl_loadgen PUBLIC ${PROJECT_SOURCE_DIR})
mugl_target_warnings(mugl_loadgen)
target_link_libraries(mugl_loadgen PUBLIC
  mugl_client_grpc mugl_motion mugl_proto gRPC::grpc++
  absl::status absl::strings absl::str_format absl::time
  absl::synchronization absl::random_random nlohmann_json::nlohmann_json
  PkgConfig::CPP_HTTPLIB Threads::Threads)

add_executable(mugl-loadgen mugl_loadgen_main.cc)
mugl_target_warnings(mugl-loadgen)
target_link_libraries(mugl-loadgen PRIVATE mugl_loadgen CLI11::CLI11)
