# The service contract: C++ messages and gRPC stubs for the server and client, and Python stubs
# (when Debian's grpc_python_plugin is present) for the second-language client test.
set(EFFORT_PROTO ${CMAKE_CURRENT_SOURCE_DIR}/effort/v1/motion.proto)
set(EFFORT_PROTO_OUT ${CMAKE_CURRENT_BINARY_DIR})
set(EFFORT_PROTO_CPP
  ${EFFORT_PROTO_OUT}/effort/v1/motion.pb.cc ${EFFORT_PROTO_OUT}/effort/v1/motion.pb.h
  ${EFFORT_PROTO_OUT}/effort/v1/motion.grpc.pb.cc ${EFFORT_PROTO_OUT}/effort/v1/motion.grpc.pb.h)
add_custom_command(OUTPUT ${EFFORT_PROTO_CPP}
  COMMAND protobuf::protoc --proto_path=${CMAKE_CURRENT_SOURCE_DIR} --cpp_out=${EFFORT_PROTO_OUT}
          --grpc_out=${EFFORT_PROTO_OUT} --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin> ${EFFORT_PROTO}
  DEPENDS ${EFFORT_PROTO} protobuf::protoc gRPC::grpc_cpp_plugin
  COMMENT "protoc: effort/v1/motion.proto (C++)")
# The contract with its comments, for the generated service reference (docs/reference/api.md).
set(EFFORT_PROTO_DESCRIPTOR ${EFFORT_PROTO_OUT}/effort/v1/motion.desc CACHE INTERNAL "The service's descriptor set")
add_custom_command(OUTPUT ${EFFORT_PROTO_DESCRIPTOR}
  COMMAND protobuf::protoc --proto_path=${CMAKE_CURRENT_SOURCE_DIR} --include_source_info
          --descriptor_set_out=${EFFORT_PROTO_DESCRIPTOR} ${EFFORT_PROTO}
  DEPENDS ${EFFORT_PROTO} protobuf::protoc
  COMMENT "protoc: effort/v1/motion.proto (descriptor set with comments)")
add_custom_target(effort_proto_descriptor ALL DEPENDS ${EFFORT_PROTO_DESCRIPTOR})
add_library(effort_proto STATIC ${EFFORT_PROTO_CPP})
target_include_directories(effort_proto PUBLIC ${EFFORT_PROTO_OUT})
target_link_libraries(effort_proto PUBLIC gRPC::grpc++ protobuf::libprotobuf)
# Generated code is not ours to warn about.
target_compile_options(effort_proto PRIVATE -w)

find_program(EFFORT_GRPC_PYTHON_PLUGIN grpc_python_plugin)
if(EFFORT_GRPC_PYTHON_PLUGIN)
  set(EFFORT_PY_OUT ${CMAKE_BINARY_DIR}/python)
  set(EFFORT_PROTO_PY ${EFFORT_PY_OUT}/effort/v1/motion_pb2.py ${EFFORT_PY_OUT}/effort/v1/motion_pb2_grpc.py)
  add_custom_command(OUTPUT ${EFFORT_PROTO_PY}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${EFFORT_PY_OUT}
    COMMAND protobuf::protoc --proto_path=${CMAKE_CURRENT_SOURCE_DIR} --python_out=${EFFORT_PY_OUT}
            --grpc_out=${EFFORT_PY_OUT} --plugin=protoc-gen-grpc=${EFFORT_GRPC_PYTHON_PLUGIN} ${EFFORT_PROTO}
    DEPENDS ${EFFORT_PROTO} protobuf::protoc
    COMMENT "protoc: effort/v1/motion.proto (Python)")
  add_custom_target(effort_python_stubs ALL DEPENDS ${EFFORT_PROTO_PY})
endif()
