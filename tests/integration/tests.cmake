# Integration tests: real servers on 127.0.0.1 port 0 (in-process, and the
# mugl-server binary as a subprocess for signals), with small random
# checkpoints and, when ../shared is present, the published weights.
add_library(mugl_integration_support STATIC
  ${CMAKE_CURRENT_LIST_DIR}/integration_support.cc)
target_include_directories(mugl_integration_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mugl_integration_support PUBLIC mugl_server
  mugl_server_test_support GTest::gtest)

set(MUGL_INTEGRATION_LIBS mugl_integration_support mugl_server
    mugl_server_test_support)
mugl_add_test(integration/generate_test ${MUGL_INTEGRATION_LIBS})
mugl_add_test(integration/abuse_test ${MUGL_INTEGRATION_LIBS})
mugl_add_test(integration/admin_test ${MUGL_INTEGRATION_LIBS})
mugl_add_test(integration/health_metrics_test ${MUGL_INTEGRATION_LIBS})
mugl_add_test(integration/tls_test ${MUGL_INTEGRATION_LIBS})
mugl_add_test(integration/published_weights_test ${MUGL_INTEGRATION_LIBS})
mugl_add_test(integration/http_test ${MUGL_INTEGRATION_LIBS})
mugl_add_test(integration/shutdown_test ${MUGL_INTEGRATION_LIBS})
add_dependencies(shutdown_test mugl-server)
mugl_add_test(integration/train_swap_test ${MUGL_INTEGRATION_LIBS} mugl_train)
