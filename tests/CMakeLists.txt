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
