# The motion service: a model host with dynamic batching (transport-free), the operations over it
# (motion_api), and its gRPC and HTTP front ends; web/ is the studio page the HTTP one serves.
file(GLOB EFFORT_SERVICE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
find_package(OpenSSL REQUIRED)  # the HTTP front serves its TLS connections itself (http_connection.cpp)
add_library(effort_services STATIC ${EFFORT_SERVICE_SOURCES})
target_link_libraries(effort_services PUBLIC effort_torch_api effort_proto gRPC::grpc++ gRPC::grpc++_reflection PkgConfig::HTTPLIB OpenSSL::SSL)
effort_use_torch(effort_services)
if(EFFORT_WITH_WEB)
  add_subdirectory(web)
else()
  set(EFFORT_WEB_DIR "" CACHE INTERNAL "The built web studio")
  set(EFFORT_WEB_BUILT OFF CACHE INTERNAL "Whether the web studio is built")
  message(STATUS "web studio: not built (EFFORT_WITH_WEB=OFF)")
endif()
