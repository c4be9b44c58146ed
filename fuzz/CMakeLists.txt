# libFuzzer targets for everything that parses untrusted bytes. Built only
# with -DMUGL_FUZZ=ON and clang (scripts/fuzz does both, in build-asan/, the
# AddressSanitizer + UBSan build the sanitized test suite uses too).
if(NOT MUGL_FUZZ)
  return()
endif()
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "MUGL_FUZZ needs clang (CC=clang CXX=clang++)")
endif()

function(mugl_fuzzer name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

mugl_fuzzer(torch_file_fuzzer mugl_model)
mugl_fuzzer(npy_fuzzer mugl_motion)
mugl_fuzzer(npz_fuzzer mugl_motion)
mugl_fuzzer(body_model_fuzzer mugl_body)
mugl_fuzzer(checkpoint_fuzzer mugl_model)
mugl_fuzzer(manifest_fuzzer mugl_motion)
mugl_fuzzer(request_fuzzer mugl_server)
mugl_fuzzer(json_request_fuzzer mugl_server)
mugl_fuzzer(timeline_request_fuzzer mugl_server)
mugl_fuzzer(dataset_fuzzer mugl_train)
mugl_fuzzer(smplx_dataset_fuzzer mugl_train)

# Reads the six datasets of an HDF5 file with libhdf5 alone: the reproducer
# of the libhdf5 bugs in hdf5-known/ (docs/sanitizers.md, "Fuzzing").
find_package(HDF5 REQUIRED COMPONENTS C)
add_executable(hdf5_read_all hdf5-known/read_all.cc)
target_include_directories(hdf5_read_all PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(hdf5_read_all PRIVATE ${HDF5_C_LIBRARIES})

# Writes small valid inputs of every format as seed corpora (scripts/fuzz).
add_executable(fuzz_seeds fuzz_seeds.cc)
# The body-model seeds come from the tests' synthetic SMPL-X model.
target_link_libraries(fuzz_seeds PRIVATE mugl_train mugl_proto
                      mugl_body_test_support)
