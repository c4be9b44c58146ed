# The serving library (services, scheduler, registry, reactor, metrics) and
# the mugl-server executable. No LibTorch header is included here: the model
# is reached through model/generator.h's plain C++ types.
find_package(prometheus-cpp CONFIG REQUIRED GLOBAL)

file(GLOB MUGL_SERVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
list(FILTER MUGL_SERVER_SOURCES EXCLUDE REGEX "/main\\.cc$")
add_library(mugl_server STATIC ${MUGL_SERVER_SOURCES})
target_include_directories(mugl_server PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(mugl_server PRIVATE -Wall -Wextra -Wno-unused-parameter
  $<$<CXX_COMPILER_ID:Clang>:-Wthread-safety>)
target_link_libraries(mugl_server PUBLIC
  mugl_proto mugl_model
  gRPC::grpc++ gRPC::grpc++_reflection
  prometheus-cpp::core
  absl::status absl::statusor absl::strings absl::str_format absl::time
  absl::synchronization absl::flat_hash_map absl::random_random
  Threads::Threads)

add_executable(mugl-server main.cc)
target_link_libraries(mugl-server PRIVATE mugl_server absl::flags
                      absl::flags_parse absl::flags_usage)
