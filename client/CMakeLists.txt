# Client-side code. Each part lives in its own folder and is added here.
#
# export/: the file exporters (JSON, NPY, BVH, HTML) shared by mugl-client and
# mugl-sample; no gRPC.
add_subdirectory(export)

# Further client parts (the gRPC command-line client, the viewer, the load
# generator) are added below by their owners, e.g.:
#   add_subdirectory(cli)
