# The call core both edges share: a request's validation and model
# selection, admission and the drain, one Generate call's life, the unary
# calls, the conversion to public messages. No gRPC, no HTTP library.
add_library(mugl_server_core STATIC
  call_admission.cc       # calls in progress, the drain
  call_record.cc          # a finished call in the metrics
  generate_call.cc        # one Generate call's life, for both edges
  generate_call_state.cc  # its states and legal moves
  generation_request.cc   # a GenerateRequest -> a scheduler job
  model_selection.cc      # request selectors -> a model version
  proto_conversion.cc     # model results -> the public messages
  request_validation.cc   # GenerateRequest against model and limits
  task_pool.cc            # background threads (timeline composition)
  timeline_call.cc        # one GenerateTimeline call's life, both edges
  timeline_parts.cc       # a timeline -> TimelinePart messages
  timeline_request.cc     # a timeline request -> its spec and plan
  unary_calls.cc          # ListActions, GetModelInfo, ListModels, ready
)
target_include_directories(mugl_server_core PUBLIC ${PROJECT_SOURCE_DIR})
mugl_target_warnings(mugl_server_core)
target_link_libraries(mugl_server_core PUBLIC
  mugl_server_batching mugl_server_models mugl_server_ops mugl_proto
  mugl_motion mugl_timeline absl::status absl::statusor absl::strings absl::time
  absl::synchronization absl::random_random)
