cmake_minimum_required(VERSION 3.25)
project(mugl_serve LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MUGL_FUZZ "Build the libFuzzer targets in fuzz/ (clang)" OFF)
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

# The BLAS LibTorch already loads (OpenBLAS via the Debian alternative); the
# fast path calls its CBLAS interface directly on our own buffers.
find_library(MUGL_OPENBLAS openblas REQUIRED)

enable_testing()
include(GoogleTest)

# Folders are added once they have a CMakeLists.txt.
foreach(folder model proto server client tools tests bench fuzz)
  if(EXISTS ${PROJECT_SOURCE_DIR}/${folder}/CMakeLists.txt)
    add_subdirectory(${folder})
  endif()
endforeach()
