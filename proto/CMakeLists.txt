# The public gRPC contract (proto/mugl/v1/*.proto), compiled by protoc and
# grpc_cpp_plugin into the library mugl_proto. Generated files go to the build
# tree as mugl/v1/<name>.pb.h and .grpc.pb.h (include them as such).
find_package(Protobuf REQUIRED GLOBAL)
find_package(gRPC CONFIG REQUIRED GLOBAL
  PATHS /usr/lib/x86_64-linux-gnu/cmake/grpc)
find_program(MUGL_GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)

set(MUGL_PROTO_NAMES motion admin)
set(MUGL_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR}/gen)
file(MAKE_DIRECTORY ${MUGL_PROTO_OUT})

set(generated)
foreach(name ${MUGL_PROTO_NAMES})
  set(proto ${CMAKE_CURRENT_SOURCE_DIR}/mugl/v1/${name}.proto)
  set(outputs
    ${MUGL_PROTO_OUT}/mugl/v1/${name}.pb.cc
    ${MUGL_PROTO_OUT}/mugl/v1/${name}.pb.h
    ${MUGL_PROTO_OUT}/mugl/v1/${name}.grpc.pb.cc
    ${MUGL_PROTO_OUT}/mugl/v1/${name}.grpc.pb.h)
  file(GLOB all_protos ${CMAKE_CURRENT_SOURCE_DIR}/mugl/v1/*.proto)
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND protobuf::protoc
      --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
      --cpp_out=${MUGL_PROTO_OUT}
      --grpc_out=${MUGL_PROTO_OUT}
      --plugin=protoc-gen-grpc=${MUGL_GRPC_CPP_PLUGIN}
      ${proto}
    DEPENDS ${all_protos}
    COMMENT "protoc mugl/v1/${name}.proto"
    VERBATIM)
  list(APPEND generated ${outputs})
endforeach()

add_library(mugl_proto STATIC ${generated})
target_include_directories(mugl_proto PUBLIC ${MUGL_PROTO_OUT})
target_link_libraries(mugl_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
