# The serving library, one CMake library per room (docs/architecture.md,
# "The service"), and the mugl-server executable. Builds on mugl_model and
# mugl_motion, never on mugl_train; no LibTorch header is included here: the
# model is reached through model/generator.h's plain C++ types.
#
#   ops/       metrics, log                      (no other room)
#   models/    the served versions               (ops)
#   batching/  the dynamic batcher               (models, ops)
#   security/  tokens, checkpoint paths, TLS     (gRPC credentials)
#   core/      the call core both edges share    (batching, models, ops)
#   grpc/      the gRPC edge                     (core, security)
#   http/      the HTTP edge and the playground  (core; Boost.Beast)
#   server.cc  wires them; main.cc the flags
find_package(prometheus-cpp CONFIG REQUIRED GLOBAL)
find_package(Boost 1.74 REQUIRED)
find_package(OpenSSL REQUIRED)

add_subdirectory(ops)
add_subdirectory(models)
add_subdirectory(batching)
add_subdirectory(security)
add_subdirectory(core)
add_subdirectory(grpc)
add_subdirectory(http)

add_library(mugl_server STATIC
  server.cc          # the whole server from its rooms
  server_options.cc  # every option, checked in one place
)
target_include_directories(mugl_server PUBLIC ${PROJECT_SOURCE_DIR})
mugl_target_warnings(mugl_server)
target_link_libraries(mugl_server PUBLIC
  mugl_server_grpc mugl_server_http mugl_server_core mugl_server_batching
  mugl_server_models mugl_server_security mugl_server_ops
  gRPC::grpc++ gRPC::grpc++_reflection)

add_executable(mugl-server main.cc)
mugl_target_warnings(mugl-server)
target_link_libraries(mugl-server PRIVATE mugl_server absl::flags
                      absl::flags_parse absl::flags_usage)
