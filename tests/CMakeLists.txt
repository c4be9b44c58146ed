# One GoogleTest binary per tests/<folder>/<name>_test.cc, linked to the
# library it tests. A listed test whose file does not exist yet is skipped.
set(MUGL_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared/mugl-official"
    CACHE PATH "Published weights and reference vectors (tests skip if absent)")

function(mugl_add_test path)
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/${path}.cc)
  if(NOT EXISTS ${src})
    return()
  endif()
  get_filename_component(name ${path} NAME)
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main
                        GTest::gmock)
  target_compile_definitions(${name} PRIVATE
    MUGL_SHARED_DIR="${MUGL_SHARED_DIR}"
    MUGL_BINARY_DIR="${PROJECT_BINARY_DIR}"
    MUGL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120
    PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=2")
endfunction()

mugl_add_test(model/torch_file_reader_test mugl_formats)
mugl_add_test(model/npy_test mugl_formats)
mugl_add_test(model/checkpoint_test mugl_checkpoint)
mugl_add_test(model/regular_file_test mugl_manifest)
mugl_add_test(model/rotation_test mugl_kinematics)
mugl_add_test(model/kinematics_test mugl_kinematics)
mugl_add_test(model/upsample_test mugl_kinematics)
mugl_add_test(model/frame_test mugl_kinematics)
mugl_add_test(model/counter_rng_test mugl_model)
mugl_add_test(model/mugl_net_test mugl_model)
mugl_add_test(model/golden_test mugl_model)
mugl_add_test(model/fast_decoder_test mugl_model)
mugl_add_test(model/generator_test mugl_model)
mugl_add_test(model/importer_test mugl_model)
mugl_add_test(model/random_checkpoint_test mugl_model)
mugl_add_test(model/worker_pool_test mugl_model)
mugl_add_test(model/class_lookup_test mugl_names)
mugl_add_test(model/dataset_test mugl_training)
mugl_add_test(model/train_schedule_test mugl_training)
mugl_add_test(model/train_forward_test mugl_training)
mugl_add_test(model/mmd_test mugl_training)
mugl_add_test(model/trainer_test mugl_training)
mugl_add_test(fuzz/regression_test mugl_checkpoint mugl_training mugl_server)

# Tests of the other folders register themselves in their own files.
foreach(part server integration client tools deploy)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${part}/tests.cmake)
    include(${CMAKE_CURRENT_SOURCE_DIR}/${part}/tests.cmake)
  endif()
endforeach()
