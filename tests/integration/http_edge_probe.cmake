# The HTTP edge probe (http_edge_probe.py, its docstring says what it checks):
# a mugl-server of this build on the published weights, its HTTP port held by
# thousands of idle and trickling connections, a burst of 1,000 streaming
# calls and a few bad clients, while it must keep answering normal requests
# fast, reset no connection and stay within 100 MiB of its idle RSS. Included
# by tests/integration/tests.cmake; paths relative to this folder.
#
# The weights: weights/mugl-official-199.mugl (scripts/fetch-weights), else
# the release in MUGL_SHARED_DIR imported by this build's mugl-import into a
# temporary file; neither: skipped (77), with the reason in the output. The
# --quick sizes (1,000 idle + 200 trickling connections, a 200-connection
# burst); the full sizes are the script run by hand. Alone (RUN_SERIAL): its
# latency limits must not be disturbed by other tests on the same cores.
add_test(NAME http_edge_probe
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_LIST_DIR}/http_edge_probe.py
    --server ${PROJECT_BINARY_DIR}/server/mugl-server
    --checkpoint ${PROJECT_SOURCE_DIR}/weights/mugl-official-199.mugl
    --import-from ${MUGL_SHARED_DIR}
    --importer ${PROJECT_BINARY_DIR}/tools/mugl-import
    --quick
    --json ${PROJECT_BINARY_DIR}/Testing/http_edge_probe.json)
set_tests_properties(http_edge_probe PROPERTIES
  SKIP_RETURN_CODE 77 TIMEOUT 600 LABELS probe RUN_SERIAL TRUE
  ENVIRONMENT "OMP_NUM_THREADS=2;PYTHONDONTWRITEBYTECODE=1")
