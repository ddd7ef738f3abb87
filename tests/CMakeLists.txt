include(GoogleTest)

# A test whose prerequisite this machine lacks is still registered: it fails under CI=true, naming
# what is missing, and is reported as skipped elsewhere, so the suite never silently shrinks.
function(effort_missing_prerequisite_test name what)
  add_test(NAME ${name} COMMAND sh -c "echo '${name}: prerequisite missing: ${what}'; if [ \"$CI\" = true ]; then exit 1; else exit 77; fi")
  set_tests_properties(${name} PROPERTIES SKIP_RETURN_CODE 77)
endfunction()

# A test binary: its sources, test_support, the paths the tests read, and the effort binary built
# first (tests run it). Extra arguments are the libraries it links; TORCH puts it behind the PCH.
function(effort_test_binary name timeout)
  cmake_parse_arguments(T "TORCH" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/test_support.cpp ${CMAKE_CURRENT_SOURCE_DIR}/json_schema.cpp)
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    EFFORT_SHARED_DIR="${EFFORT_SHARED_DIR}"
    EFFORT_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    EFFORT_BINARY="$<TARGET_FILE:effort>")
  add_dependencies(${name} effort)
  if(T_TORCH)
    effort_use_torch(${name})
  endif()
  # A GTEST_SKIP exits 0: ctest would count it passed, so it is reported as skipped instead (and
  # tools/test.sh fails on any skip under CI=true).
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT ${timeout} PROPERTIES TIMEOUT 600 SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endfunction()

# The sources as clang-format writes them, at most 120 columns (tools/check_format.sh).
find_program(EFFORT_CLANG_FORMAT clang-format)
if(EFFORT_CLANG_FORMAT)
  add_test(NAME Format.ClangFormat COMMAND ${CMAKE_SOURCE_DIR}/tools/check_format.sh)
else()
  effort_missing_prerequisite_test(Format.ClangFormat "clang-format (tools/setup.sh installs it)")
endif()

# The checked-in service reference is what the proto's comments say.
if(TARGET effort_api_reference)
  add_test(NAME Docs.TheServiceReferenceIsWhatTheProtoSays
           COMMAND sh -c "\"$1\" \"$2\" | diff -u \"$3\" -" sh $<TARGET_FILE:effort_api_reference> ${EFFORT_PROTO_DESCRIPTOR}
                   ${CMAKE_SOURCE_DIR}/docs/reference/api.md)
endif()

# The build refuses an upward include: a framework area's include path (its own folder and the
# areas it links, transitively) finds a header of an area below it and no header of one above.
function(effort_layering_test area header verdict)
  string(REGEX REPLACE "[/.]" "_" id "${header}")
  set(includes "$<TARGET_PROPERTY:effort_${area},INCLUDE_DIRECTORIES>")
  add_test(NAME Layering.${area}.${verdict}.${id}
           COMMAND ${CMAKE_CXX_COMPILER} -std=c++17 -fsyntax-only "-I$<JOIN:${includes},;-I>"
                   "-DEFFORT_PROBE_HEADER=\"${header}\"" ${CMAKE_CURRENT_SOURCE_DIR}/layering/probe.cpp
           COMMAND_EXPAND_LISTS)
  if(verdict STREQUAL "refused")
    # Failing for the reason claimed, not for any other.
    set_tests_properties(Layering.${area}.${verdict}.${id} PROPERTIES WILL_FAIL FALSE
                         PASS_REGULAR_EXPRESSION "${header}: No such file or directory")
  endif()
endfunction()
effort_layering_test(core framework/core/error.h builds)
effort_layering_test(core framework/motion/joints.h refused)
effort_layering_test(motion framework/core/error.h builds)
effort_layering_test(motion framework/data/dataset.h refused)
effort_layering_test(eval_scores framework/data/dataset.h builds)
effort_layering_test(eval_scores framework/sampling/run_sampler.h refused)
effort_layering_test(run framework/model/effort_model.h refused)
effort_layering_test(sampling framework/run/run_files.h builds)
effort_layering_test(sampling framework/train/trainer.h refused)
effort_layering_test(train framework/sampling/run_sampler.h builds)
effort_layering_test(train framework/eval/sampling_protocol.h refused)
effort_layering_test(distributed framework/train/trainer.h builds)
effort_layering_test(eval framework/distributed/launcher.h refused)

# The SDK as a plugin author meets it: installed into a fresh prefix, the plugin template built
# outside the checkout against it, its run trained, sampled and served; the loader's refusals.
if(EFFORT_WITH_GRPC)
  add_test(NAME Sdk.ThePluginTemplateBuiltOutOfTreeTrainsSamplesAndServes
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/sdk/plugin_template_test.sh ${CMAKE_BINARY_DIR} ${CMAKE_SOURCE_DIR}
                   ${EFFORT_SHARED_DIR}/data/bandai-namco/samples)
  set_tests_properties(Sdk.ThePluginTemplateBuiltOutOfTreeTrainsSamplesAndServes PROPERTIES TIMEOUT 900)
endif()

# The layout rules a compiler cannot see (file and function sizes, one steering model): Python,
# which a test may use.
add_test(NAME Layout.FileAndFunctionSizesAndOneSteeringModel
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/layout/check_sizes.py ${CMAKE_SOURCE_DIR})

# Tests of the torch-free layers: quick to build, no LibTorch in the process.
file(GLOB EFFORT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/integration/*.cpp)
effort_test_binary(effort_tests 60 SOURCES ${EFFORT_TEST_SOURCES} LIBS effort_framework effort_plugins)

# The torch-free unit tests (parser fuzz included) under ASan and UBSan, without the CLI: see
# EFFORT_SANITIZE in the top CMakeLists.txt and tools/test.sh.
if(EFFORT_SANITIZE)
  file(GLOB EFFORT_UNIT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
  add_executable(effort_sanitize_tests EXCLUDE_FROM_ALL ${EFFORT_UNIT_TEST_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/test_support.cpp
                 ${CMAKE_CURRENT_SOURCE_DIR}/json_schema.cpp)
  target_link_libraries(effort_sanitize_tests PRIVATE effort_framework effort_plugins GTest::gtest GTest::gtest_main)
  target_compile_definitions(effort_sanitize_tests PRIVATE
    EFFORT_SHARED_DIR="${EFFORT_SHARED_DIR}" EFFORT_SOURCE_DIR="${CMAKE_SOURCE_DIR}" EFFORT_BINARY="effort-is-not-built-with-sanitizers")
endif()

# Tests of the LibTorch layers, behind the shared precompiled header.
file(GLOB EFFORT_TORCH_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/torch/*.cpp)
effort_test_binary(effort_torch_tests 120 TORCH SOURCES ${EFFORT_TORCH_TEST_SOURCES}
                   LIBS effort_framework effort_torch effort_plugins effort_torch_plugins)
# The README's performance table is made by bench_table from the results file: tested on one.
if(EFFORT_BUILD_BENCH)
  target_compile_definitions(effort_torch_tests PRIVATE EFFORT_BENCH_TABLE="$<TARGET_FILE:bench_table>")
  add_dependencies(effort_torch_tests bench_table)
endif()

# The gRPC service: a real server on 127.0.0.1 (C++), and a client in a second language (Python,
# Debian's python3-grpcio, stubs generated from the project's proto at build time).
if(EFFORT_WITH_GRPC)
  file(GLOB EFFORT_GRPC_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/grpc/*.cpp)
  effort_test_binary(effort_grpc_tests 120 TORCH SOURCES ${EFFORT_GRPC_TEST_SOURCES}
                     LIBS effort_framework effort_torch effort_plugins effort_torch_plugins effort_services)
  execute_process(COMMAND /usr/bin/python3 -c "import grpc, google.protobuf" RESULT_VARIABLE EFFORT_PY_GRPC_MISSING OUTPUT_QUIET ERROR_QUIET)
  if(NOT TARGET effort_python_stubs OR EFFORT_PY_GRPC_MISSING)
    effort_missing_prerequisite_test(PythonClient.AgainstARealServer "python3-grpcio and python3-protobuf with the generated stubs (tools/setup.sh --test)")
    effort_missing_prerequisite_test(PythonPackage.InstallsOfflineAndDrivesARealServer "python3-grpcio, python3-protobuf and python3-venv (tools/setup.sh --test)")
  else()
    add_test(NAME PythonClient.AgainstARealServer
             COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/grpc/python_client_test.py
                     --effort $<TARGET_FILE:effort> --stubs ${CMAKE_BINARY_DIR}/python
                     --samples ${EFFORT_SHARED_DIR}/data/bandai-namco/samples --experiment ${CMAKE_SOURCE_DIR}/experiments/quickstart.yaml)
    set_tests_properties(PythonClient.AgainstARealServer PROPERTIES TIMEOUT 600)
    # The client package as a user installs it: offline, into a venv over Debian's packages, from a
    # copy of the checkout (its build would otherwise write into the source tree).
    add_test(NAME PythonPackage.InstallsOfflineAndDrivesARealServer
             COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/grpc/python_package_test.py
                     --effort $<TARGET_FILE:effort> --source-dir ${CMAKE_SOURCE_DIR}
                     --samples ${EFFORT_SHARED_DIR}/data/bandai-namco/samples --experiment ${CMAKE_SOURCE_DIR}/experiments/quickstart.yaml)
    set_tests_properties(PythonPackage.InstallsOfflineAndDrivesARealServer PROPERTIES TIMEOUT 600)
  endif()
  # The web studio in Debian's headless Chromium, driven by playwright-core (npm, pinned in
  # services/web/package-lock.json) against a real `effort serve --http`; screenshots under
  # the build folder's test-artifacts/studio.
  find_program(EFFORT_CHROMIUM chromium)
  set(EFFORT_NODE_VERSION "")
  if(EFFORT_NODE)
    execute_process(COMMAND ${EFFORT_NODE} --version OUTPUT_VARIABLE EFFORT_NODE_VERSION OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    string(REGEX REPLACE "^v" "" EFFORT_NODE_VERSION "${EFFORT_NODE_VERSION}")
  endif()
  # The pinned playwright-core (1.61) runs on Node.js 18, Debian 12's own, and later.
  if(EFFORT_WEB_BUILT AND EFFORT_CHROMIUM AND EFFORT_NODE_VERSION VERSION_GREATER_EQUAL 18
     AND EXISTS ${CMAKE_SOURCE_DIR}/services/web/node_modules/playwright-core/package.json)
    add_test(NAME Studio.BrowserTest
             COMMAND ${EFFORT_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/browser/studio_test.mjs
                     --effort $<TARGET_FILE:effort> --samples ${EFFORT_SHARED_DIR}/data/bandai-namco/samples
                     --experiment ${CMAKE_SOURCE_DIR}/experiments/quickstart.yaml --web ${EFFORT_WEB_DIR}
                     --modules ${CMAKE_SOURCE_DIR}/services/web --artifacts ${CMAKE_BINARY_DIR}/test-artifacts/studio
                     --chromium ${EFFORT_CHROMIUM})
    set_tests_properties(Studio.BrowserTest PROPERTIES TIMEOUT 600)
  else()
    effort_missing_prerequisite_test(Studio.BrowserTest
      "the built studio, chromium, Node.js >= 18 (found '${EFFORT_NODE_VERSION}') and playwright-core (tools/setup.sh --test installs them)")
  endif()
endif()
