# A plugin library for effort, built outside the effort checkout against the installed SDK:
#   cmake -S . -B build -DCMAKE_PREFIX_PATH=/where/effort/is/installed && cmake --build build
#   ctest --test-dir build
#   effort train experiment.yaml data.root=DATA     (experiment.yaml names build/libeffort_template.so)
cmake_minimum_required(VERSION 3.18)
project(effort_plugin_template LANGUAGES CXX)

find_package(effort CONFIG REQUIRED)

# The plugins: one shared library, loaded by name at run time (plugins: in an experiment file,
# --plugin LIB, or EFFORT_PLUGIN_PATH).
add_library(effort_template SHARED library.cpp gated_global.cpp gated_feed_forward.cpp)
target_link_libraries(effort_template PRIVATE effort::framework)
set_target_properties(effort_template PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})

include(CTest)
if(BUILD_TESTING)
  find_package(GTest REQUIRED)
  add_executable(template_tests tests/template_test.cpp)
  target_link_libraries(template_tests PRIVATE effort::plugin_testing GTest::gtest)
  add_dependencies(template_tests effort_template)
  add_test(NAME Template.ThePluginsLoadAndKeepTheirContract
           COMMAND template_tests $<TARGET_FILE:effort_template>)
endif()
