# mugl-client: the command-line client of mugl-server (gRPC), and the small
# library it is made of (channels, exit codes, conversions, commands), which
# mugl-loadgen shares.

# grpc.health.v1 client stubs (grpc++ installs none), generated into the
# build tree as grpc/health/v1/health{.pb,.grpc.pb}.h.
set(MUGL_HEALTH_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(MUGL_HEALTH_PROTO
    ${CMAKE_CURRENT_SOURCE_DIR}/proto/grpc/health/v1/health.proto)
set(MUGL_HEALTH_GENERATED
    ${MUGL_HEALTH_OUT}/grpc/health/v1/health.pb.cc
    ${MUGL_HEALTH_OUT}/grpc/health/v1/health.pb.h
    ${MUGL_HEALTH_OUT}/grpc/health/v1/health.grpc.pb.cc
    ${MUGL_HEALTH_OUT}/grpc/health/v1/health.grpc.pb.h)
file(MAKE_DIRECTORY ${MUGL_HEALTH_OUT})
add_custom_command(
  OUTPUT ${MUGL_HEALTH_GENERATED}
  COMMAND protobuf::protoc
    --proto_path=${CMAKE_CURRENT_SOURCE_DIR}/proto
    --cpp_out=${MUGL_HEALTH_OUT}
    --grpc_out=${MUGL_HEALTH_OUT}
    --plugin=protoc-gen-grpc=${MUGL_GRPC_CPP_PLUGIN}
    ${MUGL_HEALTH_PROTO}
  DEPENDS ${MUGL_HEALTH_PROTO}
  COMMENT "protoc grpc/health/v1/health.proto (client stubs)"
  VERBATIM)
add_library(mugl_health_client_proto STATIC ${MUGL_HEALTH_GENERATED})
target_include_directories(mugl_health_client_proto PUBLIC ${MUGL_HEALTH_OUT})
target_link_libraries(mugl_health_client_proto PUBLIC protobuf::libprotobuf
                      gRPC::grpc++)

# The gRPC basics (channels, call options, exit codes), without the
# exporters: mugl-loadgen links only these, so it does not load LibTorch.
set(MUGL_CLIENT_GRPC_SOURCES
    ${CMAKE_CURRENT_SOURCE_DIR}/channel.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/call_options.cc
    ${CMAKE_CURRENT_SOURCE_DIR}/exit_code.cc)
add_library(mugl_client_grpc STATIC ${MUGL_CLIENT_GRPC_SOURCES})
target_include_directories(mugl_client_grpc PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(mugl_client_grpc PRIVATE -Wall -Wextra
                       -Wno-unused-parameter)
target_link_libraries(mugl_client_grpc PUBLIC gRPC::grpc++ absl::status
                      absl::statusor absl::strings)

file(GLOB MUGL_CLIENT_CLI_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(FILTER MUGL_CLIENT_CLI_SOURCES EXCLUDE REGEX "_main\\.cc$")
list(REMOVE_ITEM MUGL_CLIENT_CLI_SOURCES ${MUGL_CLIENT_GRPC_SOURCES})
add_library(mugl_client_cli STATIC ${MUGL_CLIENT_CLI_SOURCES})
target_include_directories(mugl_client_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(mugl_client_cli PRIVATE -Wall -Wextra
                       -Wno-unused-parameter)
target_link_libraries(mugl_client_cli PUBLIC
  mugl_client_grpc mugl_proto mugl_health_client_proto mugl_export mugl_names
  gRPC::grpc++ absl::status absl::statusor absl::strings absl::str_format
  absl::time)

add_executable(mugl-client mugl_client_main.cc)
target_link_libraries(mugl-client PRIVATE mugl_client_cli CLI11::CLI11)
