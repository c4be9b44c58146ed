# Unit tests of the server library (tests/server/*_test.cc), plus the test
# support library shared with tests/integration/ (checkpoint files; the only
# LibTorch TU of the server's tests).
add_library(mugl_server_test_support STATIC
  ${CMAKE_CURRENT_LIST_DIR}/test_checkpoints.cc)
target_include_directories(mugl_server_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mugl_server_test_support PUBLIC mugl_model)
target_compile_definitions(mugl_server_test_support PRIVATE
  MUGL_SHARED_DIR="${MUGL_SHARED_DIR}"
  MUGL_BINARY_DIR="${PROJECT_BINARY_DIR}")

set(MUGL_SERVER_TEST_LIBS mugl_server mugl_server_test_support)
mugl_add_test(server/server_options_test ${MUGL_SERVER_TEST_LIBS})
mugl_add_test(server/grpc/status_util_test ${MUGL_SERVER_TEST_LIBS})
mugl_add_test(server/ops/log_test ${MUGL_SERVER_TEST_LIBS})
mugl_add_test(server/security/bearer_token_test ${MUGL_SERVER_TEST_LIBS})
mugl_add_test(server/security/checkpoint_path_policy_test ${MUGL_SERVER_TEST_LIBS})
mugl_add_test(server/core/request_validation_test ${MUGL_SERVER_TEST_LIBS})
mugl_add_test(server/batching/scheduler_test ${MUGL_SERVER_TEST_LIBS})
mugl_add_test(server/core/generate_call_state_test ${MUGL_SERVER_TEST_LIBS})
mugl_add_test(server/core/generate_call_test ${MUGL_SERVER_TEST_LIBS})
mugl_add_test(server/batching/job_queue_test ${MUGL_SERVER_TEST_LIBS})
mugl_add_test(server/models/model_registry_test ${MUGL_SERVER_TEST_LIBS})
mugl_add_test(server/models/repository_watcher_test ${MUGL_SERVER_TEST_LIBS})
mugl_add_test(server/models/version_policy_test ${MUGL_SERVER_TEST_LIBS})
mugl_add_test(server/http/http_json_test ${MUGL_SERVER_TEST_LIBS})
# The HTTP server on its own (toy routes, raw loopback sockets).
mugl_add_test(server/http/http_server_test mugl_server_http)
# The embedded playground page against the file it was generated from.
mugl_add_test(server/http/playground_page_test mugl_server)
target_compile_definitions(playground_page_test PRIVATE
  MUGL_PLAYGROUND_HTML="${PROJECT_SOURCE_DIR}/server/http/playground/index.html")
