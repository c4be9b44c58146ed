# mugl-loadgen and mugl_loadgen, the library it is made of (options, request
# plan, the callback-API call, the runner, the report), shared with tests.
#
# No LibTorch: only the model's NO_TORCH components (mugl_names), so that
# it starts at once.
file(GLOB MUGL_LOADGEN_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(FILTER MUGL_LOADGEN_SOURCES EXCLUDE REGEX "_main\\.cc$")
add_library(mugl_loadgen STATIC ${MUGL_LOADGEN_SOURCES})
target_include_directories(mugl_loadgen PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(mugl_loadgen PRIVATE -Wall -Wextra
                       -Wno-unused-parameter)
target_link_libraries(mugl_loadgen PUBLIC
  mugl_client_grpc mugl_names mugl_proto gRPC::grpc++
  absl::status absl::strings absl::str_format absl::time
  absl::synchronization absl::random_random nlohmann_json::nlohmann_json
  Threads::Threads)

add_executable(mugl-loadgen mugl_loadgen_main.cc)
target_link_libraries(mugl-loadgen PRIVATE mugl_loadgen CLI11::CLI11)
