# The served model versions: registry, states, the repository watcher and
# its version policy. No gRPC, no HTTP, no public protos.
add_library(mugl_server_models STATIC
  model_registry.cc       # versions by model, loads, unloads, Resolve
  model_version_state.cc  # a version's states and legal transitions
  repository_watcher.cc   # polls the model repository, applies the policy
  version_policy.cc       # which versions to serve (latest N + labelled)
)
target_include_directories(mugl_server_models PUBLIC ${PROJECT_SOURCE_DIR})
mugl_target_warnings(mugl_server_models)
target_link_libraries(mugl_server_models PUBLIC
  mugl_model mugl_motion mugl_server_ops absl::status absl::statusor
  absl::synchronization Threads::Threads)
