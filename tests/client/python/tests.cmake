# Tests of the Python package mugl_client (client/python), included by
# tests/client/tests.cmake; paths relative to this folder. pytest (Debian's
# python3-pytest, run by /usr/bin/python3) against real mugl-servers on
# 127.0.0.1 port 0: one ctest entry per test file. A file whose tests all
# skip (no published weights, no PyTorch for the stream tests) exits 77 and
# is reported as skipped, with the reason in its output.
set(MUGL_PYTHON_TESTS
  test_version        # the package's version is the project's; pip install
  test_client         # Client: every method, errors, retries, reproducibility
  test_aio_admin      # AsyncClient and AdminClient
  test_export         # Motion.to_json / to_npz equal mugl-client's files
  test_smplx          # to_smplx / write_smplx: layout, FK, the C++ export
  test_torch_stream   # MotionStream and collate_motions under a DataLoader
  test_models         # list_models, model= / model_version=, NOT_FOUND
  test_timeline       # Client/AsyncClient.timeline: parts, ranges, errors
)
foreach(name ${MUGL_PYTHON_TESTS})
  add_test(NAME python_${name}
    COMMAND ${MUGL_PYTHON3} -m pytest -q -rs -p no:cacheprovider
      ${CMAKE_CURRENT_LIST_DIR}/${name}.py
    WORKING_DIRECTORY ${CMAKE_CURRENT_LIST_DIR})
  set_tests_properties(python_${name} PROPERTIES
    SKIP_RETURN_CODE 77 TIMEOUT 180 LABELS python
    ENVIRONMENT "PYTHONPATH=${MUGL_PYTHON_PACKAGE_ROOT};MUGL_BUILD_DIR=${PROJECT_BINARY_DIR};MUGL_SOURCE_DIR=${PROJECT_SOURCE_DIR};MUGL_SHARED_DIR=${MUGL_SHARED_DIR};OMP_NUM_THREADS=2;PYTHONDONTWRITEBYTECODE=1")
endforeach()
