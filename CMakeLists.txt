cmake_minimum_required(VERSION 3.18)
project(effort LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  message(STATUS "ccache: ${CCACHE_PROGRAM}")
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_SOURCE_DIR}/cmake)
include(EffortResources)
include(EffortTorch)

find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
# Boost.Math's distributions (header-only): the statistics' tests of significance.
find_package(Boost 1.74 REQUIRED)
find_package(PNG REQUIRED)
find_package(GIF REQUIRED)
find_package(LibArchive REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)

# Every target of the project links effort_compile_options (the framework's areas directly, the rest
# through effort_source_root): warnings and sanitizer flags are its usage requirements, not
# directory-wide settings, so a target that is not ours (the generated proto code) keeps its own.
# The checkout's root is the include root of everything above the framework only: each framework
# area sees its own folder and the areas below it (framework/CMakeLists.txt).
add_library(effort_compile_options INTERFACE)
add_library(effort_source_root INTERFACE)
target_include_directories(effort_source_root INTERFACE ${CMAKE_SOURCE_DIR})
target_link_libraries(effort_source_root INTERFACE effort_compile_options)
# -Winvalid-pch: a target that cannot use the shared LibTorch precompiled header says so (and fails
# the CI build) instead of silently compiling the headers again.
# -pthread everywhere: gRPC's targets add it (it defines _REENTRANT), and the precompiled header
# must be built the way every target that reuses it compiles.
# -fPIC everywhere: the framework's objects make the SDK's shared library too, and the one
# precompiled header must be built as every target that reuses it compiles (CMake's own
# position-independent setting would give executables -fPIE instead).
target_compile_options(effort_compile_options INTERFACE
  -Wall -Wextra -Wno-unused-parameter -Wno-missing-field-initializers -Winvalid-pch -pthread -fPIC)
# CI builds with warnings as errors (tools/setup.sh sets it under CI=true).
option(EFFORT_WERROR "Treat compiler warnings as errors" OFF)
if(EFFORT_WERROR)
  target_compile_options(effort_compile_options INTERFACE -Werror)
endif()
# __FILE__ (the plugin registries' "registered at") names files relative to the checkout: no
# source path of the machine that built it is baked into the binary.
target_compile_options(effort_compile_options INTERFACE -ffile-prefix-map=${CMAKE_SOURCE_DIR}/=)

# AddressSanitizer and UndefinedBehaviorSanitizer, for the torch-free layers (LibTorch is not built
# with them): configure a build folder of its own and build the target effort_sanitize_tests.
option(EFFORT_SANITIZE "Build with ASan and UBSan (target effort_sanitize_tests)" OFF)
if(EFFORT_SANITIZE)
  target_compile_options(effort_compile_options INTERFACE
    -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
  target_link_options(effort_compile_options INTERFACE -fsanitize=address,undefined)
endif()

# The location of ../shared that the tests read (the CLI finds it at run time: core/shared_data.h).
set(EFFORT_SHARED_DIR "${CMAKE_SOURCE_DIR}/../shared" CACHE PATH "Folder with the shared data")

# What to build: the framework and the CLI always; each of these can be turned off.
option(EFFORT_WITH_GRPC "Build the gRPC motion service and client (services/, proto/)" ON)
option(EFFORT_WITH_WEB "Bundle the web studio page the HTTP front end serves (needs node and npm ci; with EFFORT_WITH_GRPC)" ON)
option(EFFORT_BUILD_TESTS "Build the GoogleTest suites and register them with CTest" ON)
option(EFFORT_BUILD_BENCH "Build the benchmarks in bench/ (run by hand)" ON)
if(EFFORT_WITH_GRPC)
  find_package(Protobuf REQUIRED)
  find_package(gRPC CONFIG REQUIRED)
  # The HTTP front end (the web studio and its JSON API): Debian's cpp-httplib.
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
endif()

add_subdirectory(framework)
add_subdirectory(plugins)
include(EffortSdk)
if(EFFORT_WITH_GRPC)
  add_subdirectory(proto)
  add_subdirectory(services)
endif()
add_subdirectory(tools)

include(CTest)
if(BUILD_TESTING AND EFFORT_BUILD_TESTS)
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(EFFORT_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# `cmake --install build --prefix P`: P/bin/effort, the studio page in P/share/effort/web (where
# `effort serve --http` looks beside its program) and the experiment files in P/share/effort/experiments.
include(GNUInstallDirs)
# An installed binary keeps the library paths it was linked with (LibTorch outside /usr/lib too),
# and finds the SDK's libeffort.so beside it in ../lib.
set_target_properties(effort PROPERTIES INSTALL_RPATH_USE_LINK_PATH ON INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
install(TARGETS effort RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
if(EFFORT_WEB_BUILT)
  install(DIRECTORY ${EFFORT_WEB_DIR}/ DESTINATION ${CMAKE_INSTALL_DATADIR}/effort/web)
endif()
install(DIRECTORY ${CMAKE_SOURCE_DIR}/experiments/ DESTINATION ${CMAKE_INSTALL_DATADIR}/effort/experiments)
