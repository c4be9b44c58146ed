# Tests of client/ (included by tests/CMakeLists.txt). Paths are relative to
# tests/.

# --- client/export: the exporters ------------------------------------------
# Generators over a random checkpoint and the published weights, compiled
# once for all exporter tests (the exporters themselves build on mugl_motion
# alone; the motions they are tested on come from the model).
add_library(mugl_export_test_support STATIC
            ${CMAKE_CURRENT_SOURCE_DIR}/client/export/test_motions.cc)
target_include_directories(mugl_export_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mugl_export_test_support PUBLIC mugl_export mugl_model
                      GTest::gtest)
target_compile_definitions(mugl_export_test_support PRIVATE
  MUGL_SHARED_DIR="${MUGL_SHARED_DIR}")

mugl_add_test(client/export/export_basics_test mugl_export)
mugl_add_test(client/export/euler_test mugl_export)
mugl_add_test(client/export/json_writer_test mugl_export_test_support)
mugl_add_test(client/export/npz_writer_test mugl_export_test_support)
mugl_add_test(client/export/bvh_writer_test mugl_export_test_support)
mugl_add_test(client/export/html_writer_test mugl_export_test_support)
mugl_add_test(client/export/exporter_test mugl_export_test_support)

# The BVH test also reads the files with three.js's BVHLoader under node
# (tests/client/node, installed by scripts/setup from its lock file), the
# HTML test decodes Chromium's screenshots with libpng, and the NPZ test
# inflates with zlib.
find_package(PNG REQUIRED)
target_link_libraries(html_writer_test PRIVATE PNG::PNG)
find_package(ZLIB REQUIRED)
target_link_libraries(npz_writer_test PRIVATE ZLIB::ZLIB)

# --- client/cli and client/loadgen ------------------------------------------
include(${CMAKE_CURRENT_LIST_DIR}/tests_cli.cmake)
