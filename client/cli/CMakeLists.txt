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
# exporters: mugl-loadgen links only these.
add_library(mugl_client_grpc STATIC
  call_options.cc  # deadlines and the admin token of a call
  channel.cc       # plaintext or TLS channels to a server
  exit_code.cc     # exit codes and the gRPC codes they stand for
)
target_include_directories(mugl_client_grpc PUBLIC ${PROJECT_SOURCE_DIR})
mugl_target_warnings(mugl_client_grpc)
target_link_libraries(mugl_client_grpc PUBLIC mugl_motion gRPC::grpc++
                      absl::status absl::statusor absl::strings)

add_library(mugl_client_cli STATIC
  admin_commands.cc     # load-checkpoint
  class_resolution.cc   # --class / --segment classes against ModelInfo
  command_failure.cc    # a command's failure as a Status with its exit code
  generate_command.cc   # generate
  info_commands.cc      # actions, info, models, health
  model_info_text.cc    # human-readable ModelInfo, class and model lists
  model_selector.cc     # --model / --model-version and their NOT_FOUND
  model_session.cc      # the stub, ModelInfo, the export context of a call
  motion_conversion.cc  # Motion messages -> the exporters' types
  output_flags.cc       # --format ... --out: checks, body model, writing
  progress_bar.cc       # the progress bar of long generations
  timeline_assembly.cc  # TimelinePart messages -> one checked motion
  timeline_command.cc   # timeline
)
target_include_directories(mugl_client_cli PUBLIC ${PROJECT_SOURCE_DIR})
mugl_target_warnings(mugl_client_cli)
target_link_libraries(mugl_client_cli PUBLIC
  mugl_client_grpc mugl_proto mugl_health_client_proto mugl_export
  mugl_timeline mugl_motion gRPC::grpc++ absl::status absl::statusor
  absl::strings absl::str_format absl::time)

add_executable(mugl-client mugl_client_main.cc)
mugl_target_warnings(mugl-client)
target_link_libraries(mugl-client PRIVATE mugl_client_cli CLI11::CLI11)
