# Client-side code: it builds on mugl_motion and mugl_proto only, never on
# LibTorch (tests/layout/dependency_rule_test.sh checks the includes and that
# mugl-client and mugl-loadgen do not link libtorch).
#
# cli/: mugl-client, the gRPC command-line client; loadgen/: mugl-loadgen,
# the load generator bench/serve runs; python/: the Python package
# mugl_client (target mugl_python); blender/: the Blender add-on (target
# mugl_blender_zip). The file exporters mugl-client writes
# with (mugl_export) are in motion/export/, shared with mugl-sample and the
# server.
add_subdirectory(cli)
add_subdirectory(loadgen)
add_subdirectory(python)
add_subdirectory(blender)
