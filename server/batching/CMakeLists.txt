# The dynamic batcher and its job queue. No gRPC, no HTTP, no public protos.
add_library(mugl_server_batching STATIC
  job_queue.cc  # the batcher's jobs and their accounting
  scheduler.cc  # the batcher and delivery threads
)
target_include_directories(mugl_server_batching PUBLIC ${PROJECT_SOURCE_DIR})
mugl_target_warnings(mugl_server_batching)
target_link_libraries(mugl_server_batching PUBLIC
  mugl_server_models mugl_server_ops mugl_model absl::status absl::statusor
  absl::synchronization Threads::Threads)
