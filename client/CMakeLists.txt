# Client-side code. Each part lives in its own folder and is added here.
#
# export/: the file exporters (JSON, NPY, BVH, HTML) shared by mugl-client and
# mugl-sample; no gRPC.
add_subdirectory(export)

# Further client parts (the gRPC command-line client, the viewer, the load
# generator) are added below by their owners, e.g.:
#   add_subdirectory(cli)

# cli/: mugl-client, the gRPC command-line client. loadgen/: mugl-loadgen,
# the load generator the service benchmark (bench/serve) runs.
add_subdirectory(cli)
add_subdirectory(loadgen)
