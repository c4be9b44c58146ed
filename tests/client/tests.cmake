# Tests of client/ (included by tests/CMakeLists.txt). Paths are relative to
# tests/.

# The exporters' tests (motion/export) are in tests/CMakeLists.txt, with the
# other motion/ tests.

# --- client/cli and client/loadgen ------------------------------------------
include(${CMAKE_CURRENT_LIST_DIR}/tests_cli.cmake)

# --- client/python: the Python package ---------------------------------------
include(${CMAKE_CURRENT_LIST_DIR}/python/tests.cmake)

# --- client/blender: the Blender add-on ---------------------------------------
# Debian's headless Blender (scripts/setup installs it) runs the add-on from
# its zip against mugl-server with the published weights; skips (77) with a
# message when blender, the zip, the binary or the weights are absent (the
# glTF import test also while the server has no glTF export, the timeline
# test while it has no timeline endpoint; the SMPL-X
# import test needs only the zip and the Python package, and imports the
# server's SMPL-X export too when it can).
foreach(mode generate gltf smplx timeline)
  add_test(NAME blender_addon_${mode}
    COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/blender/blender_addon_test.sh
      ${PROJECT_BINARY_DIR} ${mode})
  set_tests_properties(blender_addon_${mode} PROPERTIES
    SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS blender
    ENVIRONMENT "MUGL_SHARED_DIR=${MUGL_SHARED_DIR}")
endforeach()
