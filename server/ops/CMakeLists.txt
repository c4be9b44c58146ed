# Operations: the Prometheus metrics and structured log lines.
add_library(mugl_server_ops STATIC
  metrics.cc  # every mugl_* metric family
  log.cc      # one key=value line per event on stderr
)
target_include_directories(mugl_server_ops PUBLIC ${PROJECT_SOURCE_DIR})
mugl_target_warnings(mugl_server_ops)
target_link_libraries(mugl_server_ops PUBLIC
  prometheus-cpp::core absl::strings absl::str_format absl::time
  absl::synchronization absl::flat_hash_map)
