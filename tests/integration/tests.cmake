# Integration tests: real servers on 127.0.0.1 port 0 (in-process, and the
# mugl-server binary as a subprocess for signals), with small random
# checkpoints and, when ../shared is present, the published weights.
add_library(mugl_integration_support STATIC
  ${CMAKE_CURRENT_LIST_DIR}/integration_support.cc
  ${CMAKE_CURRENT_LIST_DIR}/server_process.cc)
target_include_directories(mugl_integration_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(mugl_integration_support PUBLIC mugl_server
  mugl_server_test_support GTest::gtest)
target_compile_definitions(mugl_integration_support PRIVATE
  MUGL_BINARY_DIR="${PROJECT_BINARY_DIR}")

set(MUGL_INTEGRATION_LIBS mugl_integration_support mugl_server
    mugl_server_test_support)
mugl_add_test(integration/generate_test ${MUGL_INTEGRATION_LIBS})
# One request repeated under concurrent load: bitwise its motions alone.
mugl_add_test(integration/batch_invariance_serve_test ${MUGL_INTEGRATION_LIBS})
mugl_add_test(integration/abuse_test ${MUGL_INTEGRATION_LIBS})
mugl_add_test(integration/admin_test ${MUGL_INTEGRATION_LIBS})
mugl_add_test(integration/health_metrics_test ${MUGL_INTEGRATION_LIBS})
mugl_add_test(integration/tls_test ${MUGL_INTEGRATION_LIBS})
mugl_add_test(integration/published_weights_test ${MUGL_INTEGRATION_LIBS})
mugl_add_test(integration/http_test ${MUGL_INTEGRATION_LIBS})
# GenerateTimeline and /v1/timelines:generate: the composer's bytes, parts,
# errors naming the segment, the queue, both edges.
mugl_add_test(integration/timeline_test ${MUGL_INTEGRATION_LIBS})
mugl_add_test(integration/shutdown_test ${MUGL_INTEGRATION_LIBS})
add_dependencies(shutdown_test mugl-server)
mugl_add_test(integration/model_repository_test ${MUGL_INTEGRATION_LIBS})
add_dependencies(model_repository_test mugl-server)
mugl_add_test(integration/train_swap_test ${MUGL_INTEGRATION_LIBS} mugl_train)

# The HTTP tests talk to the server with cpp-httplib's client (Debian's
# libcpp-httplib-dev, built with OpenSSL; its pkg-config file carries the
# matching defines): an independent HTTP implementation, not the server's.
if(NOT TARGET PkgConfig::CPP_HTTPLIB)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)
endif()
foreach(test http_test tls_test model_repository_test timeline_test)
  target_link_libraries(${test} PRIVATE PkgConfig::CPP_HTTPLIB)
endforeach()

# The playground page in Debian's headless Chromium (puppeteer-core from
# tests/integration/browser, installed by scripts/setup from its lock file)
# against mugl-server with the published weights; skips (77) with a message
# when Chromium, node, the npm packages, the binary or the weights are absent.
add_test(NAME playground_browser
  COMMAND bash ${CMAKE_CURRENT_LIST_DIR}/browser/playground_test.sh ${PROJECT_BINARY_DIR})
set_tests_properties(playground_browser PROPERTIES
  SKIP_RETURN_CODE 77 TIMEOUT 180 LABELS browser
  ENVIRONMENT "MUGL_SHARED_DIR=${MUGL_SHARED_DIR}")
include(${CMAKE_CURRENT_LIST_DIR}/http_edge_probe.cmake)
