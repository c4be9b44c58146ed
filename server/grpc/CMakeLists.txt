# The gRPC edge: MotionGenerator and ModelAdmin over the core, health.
add_library(mugl_server_grpc STATIC
  admin_service.cc     # ModelAdmin: LoadCheckpoint, token checks
  call_deadline.cc     # a call's deadline, and what a cancellation means
  generate_reactor.cc  # one Generate call's gRPC transport
  timeline_reactor.cc  # one GenerateTimeline call's gRPC transport
  health_state.cc      # grpc.health.v1 serving states
  motion_service.cc    # MotionGenerator: Generate and the unary calls
  status_util.cc       # absl::Status -> grpc::Status, in one place
)
target_include_directories(mugl_server_grpc PUBLIC ${PROJECT_SOURCE_DIR})
mugl_target_warnings(mugl_server_grpc)
target_link_libraries(mugl_server_grpc PUBLIC
  mugl_server_core mugl_server_security mugl_proto gRPC::grpc++)
