# The SDK: the framework and the in-tree plugins as one shared library (libeffort.so), so that the
# `effort` program and every plugin library loaded into it (framework/core/plugin_library.h) share
# one set of registries; installed with the public headers and a CMake package:
#   cmake --install build --prefix P
#   P/lib/libeffort.so, P/include/effort/{framework,plugins}/..., P/lib/cmake/effort/effortConfig.cmake
# and a plugin's CMakeLists.txt says find_package(effort CONFIG REQUIRED) and links effort::framework
# (its tests: effort::plugin_testing).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

get_property(effort_areas GLOBAL PROPERTY EFFORT_AREAS)
set(effort_sdk_objects)
foreach(area ${effort_areas})  # the plugins come with their direct link below
  list(APPEND effort_sdk_objects $<TARGET_OBJECTS:${area}>)
endforeach()
add_library(effort_sdk SHARED ${effort_sdk_objects})
set_target_properties(effort_sdk PROPERTIES OUTPUT_NAME effort EXPORT_NAME framework
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
target_link_libraries(effort_sdk PRIVATE effort_torch_api effort_plugins effort_torch_plugins)
# Installed, a consumer compiles against the installed headers and the same dependencies.
target_include_directories(effort_sdk INTERFACE $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/effort>)
target_link_libraries(effort_sdk INTERFACE $<INSTALL_INTERFACE:torch> $<INSTALL_INTERFACE:yaml-cpp>
                      $<INSTALL_INTERFACE:nlohmann_json::nlohmann_json>)
target_compile_features(effort_sdk INTERFACE cxx_std_17)
add_library(effort::framework ALIAS effort_sdk)

# The conformance kit for a plugin library's own tests: its checks are in libeffort.so, its
# GoogleTest line in framework/plugin_testing/gtest_kit.h (the consumer links GTest itself).
add_library(effort_sdk_kit INTERFACE)
set_target_properties(effort_sdk_kit PROPERTIES EXPORT_NAME plugin_testing)
target_link_libraries(effort_sdk_kit INTERFACE effort_sdk)
add_library(effort::plugin_testing ALIAS effort_sdk_kit)

install(TARGETS effort_sdk effort_sdk_kit EXPORT effortTargets LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
foreach(dir framework plugins)
  install(DIRECTORY ${CMAKE_SOURCE_DIR}/${dir}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/effort/${dir}
          FILES_MATCHING PATTERN "*.h")
endforeach()
install(EXPORT effortTargets NAMESPACE effort:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/effort)
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/effortConfig.cmake.in
                              ${CMAKE_BINARY_DIR}/effortConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/effort)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/effortConfigVersion.cmake VERSION 0.4 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/effortConfig.cmake ${CMAKE_BINARY_DIR}/effortConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/effort)
