# The Python package mugl_client, assembled in the build tree by the target
# mugl_python: the sources of src/mugl_client copied, the gRPC stubs of
# proto/mugl/v1 generated into src/mugl_client/_proto (protoc with Debian's
# grpc_python_plugin, their imports made relative by fix_stub_imports.py),
# and the project's version configured into _version.py and pyproject.toml.
#
#   ${CMAKE_CURRENT_BINARY_DIR}/src   PYTHONPATH for the tests
#   ${CMAKE_CURRENT_BINARY_DIR}       pip install <this folder>
#
# Needs no LibTorch, gRPC C++ or HDF5 (tests/client/python runs it).
find_program(MUGL_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
find_program(MUGL_GRPC_PYTHON_PLUGIN grpc_python_plugin REQUIRED)

set(package_dir ${CMAKE_CURRENT_BINARY_DIR}/src/mugl_client)
set(MUGL_PYTHON_PACKAGE_ROOT ${CMAKE_CURRENT_BINARY_DIR}/src CACHE INTERNAL
    "PYTHONPATH of the build tree's mugl_client (tests/client/python)")

# The package's hand-written modules, copied as they are.
set(sources
  __init__.py          # the public names
  _channel.py          # plaintext or TLS channels
  _request.py          # generate()'s / timeline()'s arguments -> requests
  _retry.py            # backoff of opt-in retries
  _proto/__init__.py   # the generated stubs' package
  admin.py             # AdminClient (load-checkpoint)
  aio.py               # AsyncClient on grpc.aio
  client.py            # Client (blocking)
  errors.py            # typed exceptions by gRPC code
  export.py            # JSON / NPZ in mugl-client's layouts
  model_info.py        # ModelInfo, Action
  models.py            # ModelList, ModelStatus, ModelVersionStatus
  motion.py            # Motion: numpy arrays + metadata
  smplx.py             # SMPL-X parameters (mugl.smplx.v1) per person
  timeline.py          # Timeline: the parts of GenerateTimeline assembled
  torch.py             # MotionStream, collate_motions (needs PyTorch)
  wire.py              # packed float arrays straight from the wire bytes
)
set(copied)
foreach(source ${sources})
  set(from ${CMAKE_CURRENT_SOURCE_DIR}/src/mugl_client/${source})
  set(to ${package_dir}/${source})
  add_custom_command(OUTPUT ${to}
    COMMAND ${CMAKE_COMMAND} -E copy ${from} ${to}
    DEPENDS ${from}
    COMMENT "mugl_client/${source}"
    VERBATIM)
  list(APPEND copied ${to})
endforeach()

# Metadata with the project's version (configured beside the package and
# copied in, so that the package folder is rebuilt whole if removed).
configure_file(_version.py.in ${CMAKE_CURRENT_BINARY_DIR}/_version.py @ONLY)
add_custom_command(OUTPUT ${package_dir}/_version.py
  COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_BINARY_DIR}/_version.py
    ${package_dir}/_version.py
  DEPENDS ${CMAKE_CURRENT_BINARY_DIR}/_version.py
  COMMENT "mugl_client/_version.py"
  VERBATIM)
list(APPEND copied ${package_dir}/_version.py)
configure_file(pyproject.toml.in ${CMAKE_CURRENT_BINARY_DIR}/pyproject.toml
               @ONLY)
configure_file(README.md ${CMAKE_CURRENT_BINARY_DIR}/README.md COPYONLY)

# The stubs: protoc writes mugl/v1/*_pb2*.py under stubs/, then
# fix_stub_imports.py moves them into the package with relative imports.
set(proto_dir ${PROJECT_SOURCE_DIR}/proto)
set(stub_names motion_pb2.py motion_pb2_grpc.py admin_pb2.py admin_pb2_grpc.py)
set(raw_dir ${CMAKE_CURRENT_BINARY_DIR}/stubs)
set(stubs)
foreach(name ${stub_names})
  list(APPEND stubs ${package_dir}/_proto/${name})
endforeach()
add_custom_command(OUTPUT ${stubs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${raw_dir}
  COMMAND protobuf::protoc --proto_path=${proto_dir}
    --python_out=${raw_dir} --grpc_out=${raw_dir}
    --plugin=protoc-gen-grpc=${MUGL_GRPC_PYTHON_PLUGIN}
    ${proto_dir}/mugl/v1/motion.proto ${proto_dir}/mugl/v1/admin.proto
  COMMAND ${MUGL_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/fix_stub_imports.py
    ${raw_dir} ${package_dir}/_proto ${stub_names}
  DEPENDS ${proto_dir}/mugl/v1/motion.proto ${proto_dir}/mugl/v1/admin.proto
    ${CMAKE_CURRENT_SOURCE_DIR}/fix_stub_imports.py
  COMMENT "Python stubs of proto/mugl/v1"
  VERBATIM)

add_custom_target(mugl_python ALL DEPENDS ${copied} ${stubs})
