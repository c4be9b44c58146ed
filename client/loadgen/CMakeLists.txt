# mugl-loadgen and mugl_loadgen, the library it is made of (options, request
# plan, the callback-API call, the runner, the report), shared with tests.
#
# No LibTorch: the model's component libraries all link it (mugl_component),
# and loading it costs a load generator about a second of CPU at start on
# this machine, so the one model source the load generator needs, the class
# lookup (absl only), is compiled here on its own.
add_library(mugl_loadgen_class_lookup STATIC
            ${PROJECT_SOURCE_DIR}/model/class_lookup.cc)
target_include_directories(mugl_loadgen_class_lookup PUBLIC
                           ${PROJECT_SOURCE_DIR})
target_link_libraries(mugl_loadgen_class_lookup PUBLIC absl::strings
                      absl::statusor absl::flat_hash_map)
file(GLOB MUGL_LOADGEN_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(FILTER MUGL_LOADGEN_SOURCES EXCLUDE REGEX "_main\\.cc$")
add_library(mugl_loadgen STATIC ${MUGL_LOADGEN_SOURCES})
target_include_directories(mugl_loadgen PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(mugl_loadgen PRIVATE -Wall -Wextra
                       -Wno-unused-parameter)
target_link_libraries(mugl_loadgen PUBLIC
  mugl_client_grpc mugl_loadgen_class_lookup mugl_proto gRPC::grpc++
  absl::status absl::strings absl::str_format absl::time
  absl::synchronization absl::random_random nlohmann_json::nlohmann_json
  Threads::Threads)

add_executable(mugl-loadgen mugl_loadgen_main.cc)
target_link_libraries(mugl-loadgen PRIVATE mugl_loadgen CLI11::CLI11)
