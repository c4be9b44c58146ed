# Tests of client/ (included by tests/CMakeLists.txt). Paths are relative to
# tests/.

# The exporters' tests (motion/export) are in tests/CMakeLists.txt, with the
# other motion/ tests.

# --- client/cli and client/loadgen ------------------------------------------
include(${CMAKE_CURRENT_LIST_DIR}/tests_cli.cmake)

# --- client/python: the Python package ---------------------------------------
include(${CMAKE_CURRENT_LIST_DIR}/python/tests.cmake)
