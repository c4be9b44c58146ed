# The model library: network, kinematics, checkpoints, generation. No gRPC.
# Split into component libraries so each can be built and tested on its own.
# HDF5 (Debian's libhdf5-dev) for the training data files.
find_package(HDF5 REQUIRED COMPONENTS C)
# mugl_component(NAME [NO_TORCH] PATTERNS...): a static library of the
# sources matching PATTERNS. NO_TORCH components must not touch LibTorch, so
# that programs built on them only (mugl-client, mugl-loadgen) start without
# loading it.
function(mugl_component name)
  set(patterns ${ARGN})
  set(torch ON)
  if(patterns AND "${ARGV1}" STREQUAL "NO_TORCH")
    list(REMOVE_AT patterns 0)
    set(torch OFF)
  endif()
  set(srcs)
  foreach(pattern ${patterns})
    file(GLOB found CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${pattern})
    list(APPEND srcs ${found})
  endforeach()
  list(FILTER srcs EXCLUDE REGEX "_main\\.cc$")
  if(NOT srcs)  # a component whose sources are not written yet
    set(srcs ${CMAKE_CURRENT_BINARY_DIR}/${name}_empty.cc)
    file(WRITE ${srcs} "")
  endif()
  add_library(${name} STATIC ${srcs})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE -Wall -Wextra -Wno-unused-parameter)
  target_link_libraries(${name} PUBLIC
    absl::status absl::statusor absl::strings absl::str_format absl::span
    absl::synchronization absl::flat_hash_map
    nlohmann_json::nlohmann_json OpenSSL::Crypto Threads::Threads)
  if(torch)
    target_link_libraries(${name} PUBLIC ${TORCH_LIBRARIES})
  endif()
endfunction()

# numpy's .npy and .npz.
mugl_component(mugl_npy NO_TORCH npy*.cc)
# Readers of PyTorch's files (legacy and zip torch.save).
mugl_component(mugl_formats torch_file_reader*.cc pickle*.cc)
target_link_libraries(mugl_formats PUBLIC mugl_npy)
# The native checkpoint's manifest and checksums; the checkpoint file itself
# (weights as tensors).
mugl_component(mugl_manifest NO_TORCH manifest*.cc sha256*.cc regular_file*.cc)
mugl_component(mugl_checkpoint checkpoint*.cc)
target_link_libraries(mugl_checkpoint PUBLIC mugl_manifest mugl_formats)
# Rotations, forward kinematics, frames and temporal upsampling on plain
# arrays; their differentiable LibTorch versions (training).
mugl_component(mugl_geometry NO_TORCH rotation.cc kinematics.cc upsample*.cc
               frame*.cc)
mugl_component(mugl_kinematics rotation_torch.cc kinematics_torch.cc)
target_link_libraries(mugl_kinematics PUBLIC mugl_geometry)
# The network, the generator, the importer.
mugl_component(mugl_model mugl_net*.cc fast_*.cc generator*.cc importer*.cc
               counter_rng*.cc latent*.cc random_checkpoint*.cc worker_pool*.cc)
mugl_component(mugl_names NO_TORCH class_lookup*.cc)
target_link_libraries(mugl_model PUBLIC mugl_checkpoint mugl_kinematics mugl_names
                      ${MUGL_OPENBLAS})
# Training data (HDF5), training, losses, MMD evaluation and plots.
mugl_component(mugl_training dataset*.cc train*.cc loss*.cc mmd*.cc eval*.cc
               svg_plot*.cc)
target_include_directories(mugl_training PUBLIC ${HDF5_INCLUDE_DIRS})
target_link_libraries(mugl_training PUBLIC mugl_model ${HDF5_C_LIBRARIES})



# The fast path's element-wise kernels are written to auto-vectorise; build
# them for AVX2/FMA when the build machine has it (MUGL_AVX2=OFF for a
# portable binary).
set(MUGL_HOST_AVX2 OFF)
if(EXISTS /proc/cpuinfo)
  file(READ /proc/cpuinfo MUGL_CPUINFO)
  if(MUGL_CPUINFO MATCHES " avx2 " AND MUGL_CPUINFO MATCHES " fma ")
    set(MUGL_HOST_AVX2 ON)
  endif()
endif()
option(MUGL_AVX2 "Build the fast kernels for AVX2 + FMA" ${MUGL_HOST_AVX2})
file(GLOB MUGL_FAST_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/fast_*.cc)
set_source_files_properties(${MUGL_FAST_SOURCES} PROPERTIES COMPILE_OPTIONS
  "$<$<BOOL:${MUGL_AVX2}>:-mavx2;-mfma>;-O3;-fno-math-errno;-fno-trapping-math")

# bench/train_bench.cc measures training: link it to mugl_training once every
# folder has been added (bench/ comes after model/).
function(mugl_link_train_bench)
  if(TARGET train_bench)
    target_link_libraries(train_bench PRIVATE mugl_training)
  endif()
endfunction()
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL mugl_link_train_bench)
