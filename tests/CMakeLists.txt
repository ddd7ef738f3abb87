include(GoogleTest)

# Tests of the torch-free layers: quick to build, no LibTorch in the process.
file(GLOB EFFORT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/integration/*.cpp)
add_executable(effort_tests ${EFFORT_TEST_SOURCES} test_support.cpp)
target_link_libraries(effort_tests PRIVATE effort_framework effort_plugins GTest::gtest GTest::gtest_main)
target_compile_definitions(effort_tests PRIVATE
  EFFORT_SHARED_DIR="${EFFORT_SHARED_DIR}"
  EFFORT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  EFFORT_BINARY="$<TARGET_FILE:effort>")
add_dependencies(effort_tests effort)
gtest_discover_tests(effort_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# Tests of the LibTorch layers, behind the shared precompiled header.
file(GLOB EFFORT_TORCH_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/torch/*.cpp)
add_executable(effort_torch_tests ${EFFORT_TORCH_TEST_SOURCES} test_support.cpp)
target_link_libraries(effort_torch_tests PRIVATE effort_framework effort_torch effort_plugins effort_torch_plugins GTest::gtest GTest::gtest_main)
target_compile_definitions(effort_torch_tests PRIVATE
  EFFORT_SHARED_DIR="${EFFORT_SHARED_DIR}"
  EFFORT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  EFFORT_BINARY="$<TARGET_FILE:effort>")
add_dependencies(effort_torch_tests effort)
effort_use_torch(effort_torch_tests)
gtest_discover_tests(effort_torch_tests DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 600)

# The gRPC service: a real server on 127.0.0.1 (C++), and a client in a second language (Python,
# Debian's python3-grpcio, stubs generated from the project's proto at build time).
if(EFFORT_WITH_GRPC)
  file(GLOB EFFORT_GRPC_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/grpc/*.cpp)
  add_executable(effort_grpc_tests ${EFFORT_GRPC_TEST_SOURCES} test_support.cpp)
  target_link_libraries(effort_grpc_tests PRIVATE effort_framework effort_torch effort_plugins effort_torch_plugins effort_services
                        GTest::gtest GTest::gtest_main)
  target_compile_definitions(effort_grpc_tests PRIVATE
    EFFORT_SHARED_DIR="${EFFORT_SHARED_DIR}"
    EFFORT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    EFFORT_BINARY="$<TARGET_FILE:effort>")
  add_dependencies(effort_grpc_tests effort)
  effort_use_torch(effort_grpc_tests)
  gtest_discover_tests(effort_grpc_tests DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 600)
  if(TARGET effort_python_stubs)
    add_test(NAME PythonClient.AgainstARealServer
             COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/grpc/python_client_test.py
                     --effort $<TARGET_FILE:effort> --stubs ${CMAKE_BINARY_DIR}/python
                     --samples ${EFFORT_SHARED_DIR}/data/bandai-namco/samples --experiment ${CMAKE_SOURCE_DIR}/experiments/quickstart.yaml)
    set_tests_properties(PythonClient.AgainstARealServer PROPERTIES TIMEOUT 600)
  endif()
endif()
