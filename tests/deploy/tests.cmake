# Tests of deploy/ (included by tests/CMakeLists.txt; paths relative to
# tests/). Both skip with exit code 77 and a message when what they need is
# absent (node and the npm packages; the binaries, nginx or the weights).
add_test(NAME deploy_static
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deploy/static_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(deploy_static PROPERTIES
  SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS deploy)

# Three servers, nginx and the load generator share the machine's cores:
# alone, so that timings (a drain, a kill mid-run) are not disturbed.
add_test(NAME deploy_replicas
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deploy/replicas_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(deploy_replicas PROPERTIES
  SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS deploy RUN_SERIAL TRUE
  ENVIRONMENT "MUGL_SHARED_DIR=${MUGL_SHARED_DIR}")
# Three replicas sharing one model repository roll a checkpoint out and back
# under load (needs the load generator's --model-versions); alone, as the
# replicas test, so that convergence times are not disturbed.
add_test(NAME deploy_rollout
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/deploy/rollout_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(deploy_rollout PROPERTIES
  SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS deploy RUN_SERIAL TRUE
  ENVIRONMENT "MUGL_SHARED_DIR=${MUGL_SHARED_DIR}")
