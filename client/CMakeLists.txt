# Client-side code: it builds on mugl_motion and mugl_proto only, never on
# LibTorch (tests/layout/dependency_rule_test.sh checks the includes and that
# mugl-client and mugl-loadgen do not link libtorch).
#
# export/: the file exporters (JSON, NPY, BVH, HTML) shared by mugl-client,
# mugl-sample and the server; cli/: mugl-client, the gRPC command-line
# client; loadgen/: mugl-loadgen, the load generator bench/serve runs.
add_subdirectory(export)
add_subdirectory(cli)
add_subdirectory(loadgen)
