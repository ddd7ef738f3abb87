file(GLOB EFFORT_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/effort/*.cpp)
if(EFFORT_WITH_GRPC)
  file(GLOB EFFORT_CLI_GRPC_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/effort/grpc/*.cpp)
  list(APPEND EFFORT_CLI_SOURCES ${EFFORT_CLI_GRPC_SOURCES})
endif()
add_executable(effort ${EFFORT_CLI_SOURCES})
# The framework and the in-tree plugins from the SDK's shared library, which plugin libraries
# loaded at run time share (cmake/EffortSdk.cmake).
target_link_libraries(effort PRIVATE effort_sdk effort_torch_api)
if(EFFORT_WITH_GRPC)
  target_link_libraries(effort PRIVATE effort_services)
  if(TARGET effort_web)
    add_dependencies(effort effort_web)  # the server and its page are built together
  endif()
endif()

set_target_properties(effort PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
effort_use_torch(effort)

# The service reference, docs/reference/api.md, from the proto's comments (a test keeps it current).
if(EFFORT_WITH_GRPC)
  add_executable(effort_api_reference ${CMAKE_CURRENT_SOURCE_DIR}/api_reference/api_reference.cpp)
  target_link_libraries(effort_api_reference PRIVATE protobuf::libprotobuf)
  add_dependencies(effort_api_reference effort_proto_descriptor)
endif()
