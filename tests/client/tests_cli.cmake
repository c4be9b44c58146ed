# Tests of mugl-client (client/cli) and mugl-loadgen (client/loadgen),
# included from tests/client/tests.cmake. Paths are relative to tests/.
#
# The end-to-end tests run the built tools as subprocesses (MUGL_BINARY_DIR)
# against in-process servers on 127.0.0.1, so they depend on the tools.
add_library(mugl_client_test_support STATIC
            ${CMAKE_CURRENT_SOURCE_DIR}/client/cli/client_test_support.cc)
target_include_directories(mugl_client_test_support PUBLIC
                           ${PROJECT_SOURCE_DIR})
target_link_libraries(mugl_client_test_support PUBLIC mugl_model)
target_compile_definitions(mugl_client_test_support PRIVATE
  MUGL_BINARY_DIR="${PROJECT_BINARY_DIR}")

mugl_add_test(client/cli/command_failure_test mugl_client_cli)
mugl_add_test(client/cli/model_selector_test mugl_client_cli)
mugl_add_test(client/cli/timeline_assembly_test mugl_client_cli)
mugl_add_test(client/cli/mugl_client_test mugl_client_test_support
              mugl_server mugl_body_test_support)
add_dependencies(mugl_client_test mugl-client mugl-sample)

mugl_add_test(client/loadgen/load_accounting_test mugl_loadgen)
mugl_add_test(client/loadgen/loadgen_test mugl_client_test_support
              mugl_server)
add_dependencies(loadgen_test mugl-loadgen mugl-server)
