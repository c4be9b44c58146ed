# One GoogleTest binary per tests/<folder>/<name>_test.cc, linked to the
# library it tests, and one ctest test of the same name that runs it; the
# folders mirror the sources (motion/, model/, train/, server/, client/, ...).
set(MUGL_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared/mugl-official"
    CACHE PATH "Published weights and reference vectors (tests skip if absent)")

function(mugl_add_test path)
  get_filename_component(name ${path} NAME)
  add_executable(${name} ${CMAKE_CURRENT_SOURCE_DIR}/${path}.cc)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  mugl_target_warnings(${name})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main
                        GTest::gmock)
  target_compile_definitions(${name} PRIVATE
    MUGL_SHARED_DIR="${MUGL_SHARED_DIR}"
    MUGL_BINARY_DIR="${PROJECT_BINARY_DIR}"
    MUGL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # One ctest test per executable, all of its GoogleTest cases in one
  # process: a process that loads LibTorch takes about 0.85 s to start (its
  # operator registrations), which, paid once per case, was half of the
  # suite's time (and more under the sanitizers). GoogleTest's XML report
  # (every case; skipped ones with their reason) goes to
  # Testing/gtest/<name>.xml, which scripts/test reads. One case alone:
  #   build/tests/<name> --gtest_filter='Suite.Case'
  add_test(NAME ${name} COMMAND ${name}
    --gtest_output=xml:${PROJECT_BINARY_DIR}/Testing/gtest/${name}.xml)
  set_tests_properties(${name} PROPERTIES
    ENVIRONMENT "OMP_NUM_THREADS=2" TIMEOUT 1200)
endfunction()

# motion/: value types and formats, no LibTorch.
mugl_add_test(motion/class_lookup_test mugl_motion)
mugl_add_test(motion/file_io_test mugl_motion)
mugl_add_test(motion/frame_test mugl_motion)
mugl_add_test(motion/token_file_test mugl_motion)
mugl_add_test(motion/http_status_codes_test mugl_motion)
mugl_add_test(motion/kinematics_test mugl_motion)
mugl_add_test(motion/model_repository_layout_test mugl_motion)
mugl_add_test(motion/npy_test mugl_motion)
mugl_add_test(motion/npz_reader_test mugl_motion)
mugl_add_test(motion/regular_file_test mugl_motion)
mugl_add_test(motion/rotation_test mugl_motion)
mugl_add_test(motion/upsample_test mugl_motion)
mugl_add_test(motion/zip_archive_test mugl_motion)

# motion/body/: the SMPL-X body model and the fitted body shape, on a
# synthetic model (the official files may not be shipped) that other tests
# link too.
add_library(mugl_body_test_support STATIC
            ${CMAKE_CURRENT_SOURCE_DIR}/motion/body/synthetic_body_model.cc)
target_include_directories(mugl_body_test_support PUBLIC ${PROJECT_SOURCE_DIR})
mugl_target_warnings(mugl_body_test_support)
find_package(ZLIB REQUIRED)
target_link_libraries(mugl_body_test_support PUBLIC mugl_motion
                      PRIVATE ZLIB::ZLIB)
mugl_add_test(motion/body/body_model_test mugl_body mugl_body_test_support)
mugl_add_test(motion/body/body_shape_test mugl_body mugl_body_test_support)
mugl_add_test(motion/body/shape_joints_test mugl_body)

# motion/timeline/: timelines of action segments on synthetic clips.
mugl_add_test(motion/timeline/timeline_spec_test mugl_timeline)
mugl_add_test(motion/timeline/timeline_plan_test mugl_timeline)
mugl_add_test(motion/timeline/timeline_blend_test mugl_timeline)
mugl_add_test(motion/timeline/timeline_compose_test mugl_timeline)
mugl_add_test(motion/timeline/segment_text_test mugl_timeline)

# motion/export/: the exporters.
# Generators over a random checkpoint and the published weights, compiled
# once for all exporter tests (the exporters themselves build on mugl_motion
# alone; the motions they are tested on come from the model).
add_library(mugl_export_test_support STATIC
            ${CMAKE_CURRENT_SOURCE_DIR}/motion/export/test_motions.cc)
target_include_directories(mugl_export_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mugl_export_test_support PUBLIC mugl_export mugl_model
                      GTest::gtest)
target_compile_definitions(mugl_export_test_support PRIVATE
  MUGL_SHARED_DIR="${MUGL_SHARED_DIR}")

mugl_add_test(motion/export/export_basics_test mugl_export)
mugl_add_test(motion/export/euler_test mugl_export)
mugl_add_test(motion/export/json_writer_test mugl_export_test_support)
mugl_add_test(motion/export/npz_writer_test mugl_export_test_support)
mugl_add_test(motion/export/smplx_writer_test mugl_export_test_support)
mugl_add_test(motion/export/bvh_writer_test mugl_export_test_support)
mugl_add_test(motion/export/gltf_writer_test mugl_export_test_support
              mugl_body_test_support)
mugl_add_test(motion/export/html_writer_test mugl_export_test_support)
mugl_add_test(motion/export/exporter_test mugl_export_test_support)
mugl_add_test(motion/export/export_files_test mugl_export_test_support)

# The BVH test also reads the files with three.js's BVHLoader under node
# (tests/client/node, installed by scripts/setup from its lock file), the glTF
# test with three.js's GLTFLoader and the Khronos glTF-Validator there, the
# HTML test decodes Chromium's screenshots with libpng, and the NPZ test
# inflates with zlib.
find_package(PNG REQUIRED)
target_link_libraries(html_writer_test PRIVATE PNG::PNG)
find_package(ZLIB REQUIRED)
target_link_libraries(npz_writer_test PRIVATE ZLIB::ZLIB)
# The npz reader's test deflates its own archives.
target_link_libraries(npz_reader_test PRIVATE ZLIB::ZLIB)

# model/: the network, the generator, checkpoints.
# Motions bitwise equal whatever their batch, position, threads or load.
mugl_add_test(model/batch_invariance_test mugl_model)
mugl_add_test(model/checkpoint_test mugl_model)
# Its allocation counter replaces operator new/delete with malloc/free, a
# pairing GCC's -Wmismatched-new-delete cannot see through.
target_compile_options(checkpoint_test PRIVATE
                       $<$<CXX_COMPILER_ID:GNU>:-Wno-mismatched-new-delete>)
mugl_add_test(model/counter_rng_test mugl_model)
mugl_add_test(model/fast_decoder_test mugl_model)
mugl_add_test(model/fast_math_test mugl_model)
mugl_add_test(model/fast_normal_test mugl_model)
mugl_add_test(model/fast_matmul_test mugl_model)
mugl_add_test(model/fast_rotation_test mugl_model)
mugl_add_test(model/generator_test mugl_model)
mugl_add_test(model/golden_test mugl_model)
mugl_add_test(model/importer_test mugl_model)
mugl_add_test(model/kinematics_torch_test mugl_model)
mugl_add_test(model/mugl_net_test mugl_model)
mugl_add_test(model/random_checkpoint_test mugl_model)
mugl_add_test(model/rotation_torch_test mugl_model)
# Timelines end to end: the random checkpoint, the published weights if present.
mugl_add_test(model/timeline_generator_test mugl_export_test_support)
mugl_add_test(model/torch_file_reader_test mugl_model)
mugl_add_test(model/worker_pool_test mugl_model)

# train/: data sets, training, evaluation.
mugl_add_test(train/dataset_test mugl_train)
mugl_add_test(train/mmd_test mugl_train)
mugl_add_test(train/eval_plots_test mugl_train)
# Runs the built mugl-eval.
mugl_add_test(train/eval_tool_test mugl_train)
mugl_add_test(train/train_forward_test mugl_train)
mugl_add_test(train/train_schedule_test mugl_train)
mugl_add_test(train/batch_norm_statistics_test mugl_train)
mugl_add_test(train/trainer_test mugl_train)
mugl_add_test(train/distributed_test mugl_train)
mugl_add_test(train/distributed_train_test mugl_train)
mugl_add_test(train/repository_publish_test mugl_train)
mugl_add_test(train/smplx_manifest_test mugl_train)
mugl_add_test(train/smplx_motion_file_test mugl_train)
mugl_add_test(train/smplx_dataset_test mugl_train)
# The round trip writes its SMPL-X files with the exporter (and a synthetic
# body model), then converts them with the library and the tool.
mugl_add_test(train/smplx_round_trip_test mugl_train mugl_export
              mugl_body_test_support)
add_dependencies(smplx_round_trip_test mugl-dataset)
add_dependencies(repository_publish_test mugl-train)
add_dependencies(distributed_train_test mugl-train)
add_dependencies(eval_tool_test mugl-eval)

# fuzz/: every kept crash input replayed through its parser.
mugl_add_test(fuzz/regression_test mugl_train mugl_server)

# Tests of the other folders register themselves in their own files.
include(${CMAKE_CURRENT_SOURCE_DIR}/server/tests.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/integration/tests.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/client/tests.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/deploy/tests.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/layout/tests.cmake)
