# The admin token, checkpoint path confinement and the ports' TLS files.
add_library(mugl_server_security STATIC
  bearer_token.cc            # the admin token, compared in constant time
  checkpoint_path_policy.cc  # which paths the admin service may load
  tls_credentials.cc         # TLS credentials of the gRPC ports
)
target_include_directories(mugl_server_security PUBLIC ${PROJECT_SOURCE_DIR})
mugl_target_warnings(mugl_server_security)
target_link_libraries(mugl_server_security PUBLIC
  mugl_motion gRPC::grpc++ absl::status absl::statusor absl::strings)
