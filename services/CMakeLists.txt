# The motion service: a model host with dynamic batching (transport-free) and its gRPC front end.
file(GLOB EFFORT_SERVICE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(effort_services STATIC ${EFFORT_SERVICE_SOURCES})
target_link_libraries(effort_services PUBLIC effort_framework effort_torch effort_proto gRPC::grpc++ gRPC::grpc++_reflection)
effort_use_torch(effort_services)
