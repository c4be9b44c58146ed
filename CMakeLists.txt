cmake_minimum_required(VERSION 3.25)
project(mugl_serve VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MUGL_FUZZ "Build the libFuzzer targets in fuzz/ (clang)" OFF)
option(MUGL_BENCH "Build the Google Benchmark programs in bench/" ON)
set(MUGL_SANITIZE "" CACHE STRING
    "Sanitizers to build with, e.g. address,undefined or thread (empty: none)")
if(MUGL_FUZZ)
  # Coverage instrumentation for the libraries the fuzzers drive.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()
if(MUGL_SANITIZE)
  add_compile_options(-fsanitize=${MUGL_SANITIZE} -fno-omit-frame-pointer)
  add_link_options(-fsanitize=${MUGL_SANITIZE})
endif()

find_package(Torch REQUIRED)
find_package(absl REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(Threads REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
# glTF 2.0 container writing (Debian's libtinygltf-dev) for the glTF export.
find_package(TinyGLTF CONFIG REQUIRED)

# OpenBLAS: the BLAS LibTorch loads (via the Debian alternative), which the
# plain decode path's products run in; model/ links it for
# openblas_set_num_threads. The fast path calls no BLAS (model/fast_matmul).
find_library(MUGL_OPENBLAS openblas REQUIRED)

# The warnings every project target is built with. With clang, the
# thread-safety analysis of the ABSL_GUARDED_BY annotations is an error (the
# sanitizer builds of CI, scripts/asan and scripts/tsan, use clang).
function(mugl_target_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wno-unused-parameter
    "$<$<CXX_COMPILER_ID:Clang>:-Wthread-safety;-Werror=thread-safety>")
endfunction()

enable_testing()

# Dependency levels first (motion <- model <- train), then the contract, the
# service and the clients built on them (docs/architecture.md).
add_subdirectory(motion)
add_subdirectory(model)
add_subdirectory(train)
add_subdirectory(proto)
add_subdirectory(server)
add_subdirectory(client)
add_subdirectory(tools)
add_subdirectory(tests)
if(MUGL_BENCH)
  add_subdirectory(bench)
endif()
add_subdirectory(fuzz)
