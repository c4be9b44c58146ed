# The dependency rule (docs/architecture.md): the includes of every folder and
# the libraries the clients link. Paths are relative to tests/.
add_test(NAME dependency_rule
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layout/dependency_rule_test.sh
    ${PROJECT_SOURCE_DIR} $<TARGET_FILE:mugl-client> $<TARGET_FILE:mugl-loadgen>)
add_test(NAME dependency_rule_self_test
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layout/dependency_rule_test.sh
    --self-test)
set_tests_properties(dependency_rule dependency_rule_self_test PROPERTIES
  LABELS layout TIMEOUT 120)
