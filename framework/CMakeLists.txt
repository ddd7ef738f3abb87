# The engine: one library per area, each linking only the areas below it. An area sees no header
# but its own and those of the areas it links: each one's include root (build/layers/AREA) holds
# nothing but a link to its own folder, and the checkout's root is not on a framework target's
# include path, so an upward include fails to build (tests/layering checks that it does).
#
#   core < motion < data, sweep < eval_scores            (torch-free)
#   core < diffusion, model;  core, motion, data < run    (LibTorch, behind one precompiled header)
#   diffusion, model, run < sampling < eval (with eval_scores)
#   sampling < train < distributed (a distillation's teacher steps as the sampler does)
#   model, distributed < plugin_testing (the conformance kit)
#
# Areas are OBJECT libraries, so that their self-registering pieces (config sections, protocols,
# commands) are never dropped by the linker. The consumers above the framework (plugins, services,
# tools, tests, benches) link the two aggregates, effort_framework (torch-free) and effort_torch.

# effort_area(NAME [TORCH] [FOLDER dir] SOURCES ... [DEPS area ...] [LIBS lib ...])
function(effort_area name)
  cmake_parse_arguments(A "TORCH" "FOLDER" "SOURCES;DEPS;LIBS" ${ARGN})
  if(NOT A_FOLDER)
    set(A_FOLDER ${name})
  endif()
  set(root "${CMAKE_BINARY_DIR}/layers/${name}")
  file(MAKE_DIRECTORY "${root}/framework")
  file(CREATE_LINK "${CMAKE_CURRENT_SOURCE_DIR}/${A_FOLDER}" "${root}/framework/${A_FOLDER}" SYMBOLIC)
  add_library(effort_${name} OBJECT ${A_SOURCES})
  target_include_directories(effort_${name} PUBLIC "${root}")
  list(TRANSFORM A_DEPS PREPEND effort_)
  target_link_libraries(effort_${name} PUBLIC effort_compile_options ${A_DEPS} ${A_LIBS})
  if(A_TORCH)
    effort_use_torch(effort_${name})
  endif()
  if(A_TORCH)
    set_property(GLOBAL APPEND PROPERTY EFFORT_TORCH_AREAS effort_${name})
  else()
    set_property(GLOBAL APPEND PROPERTY EFFORT_TORCH_FREE_AREAS effort_${name})
  endif()
endfunction()

macro(effort_sources var)
  set(${var})
  foreach(pattern ${ARGN})
    file(GLOB found CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${pattern})
    list(APPEND ${var} ${found})
  endforeach()
endmacro()

effort_sources(core_sources core/*.cpp)
# OpenSSL's libcrypto: the SHA-256 a run records of each plugin library; libdl: loading them.
find_package(OpenSSL REQUIRED)
effort_area(core SOURCES ${core_sources}
  LIBS yaml-cpp nlohmann_json::nlohmann_json Boost::headers LibArchive::LibArchive ZLIB::ZLIB PNG::PNG GIF::GIF
       Threads::Threads OpenSSL::Crypto ${CMAKE_DL_LIBS})
# A plugin library states the LibTorch it was built with; the framework compares it with its own.
target_compile_definitions(effort_core PRIVATE EFFORT_TORCH_VERSION="${EFFORT_TORCH_VERSION}")
effort_sources(motion_sources motion/*.cpp)
effort_area(motion SOURCES ${motion_sources} DEPS core)
file(GLOB EFFORT_SKELETONS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/motion/skeletons/*.yaml)
effort_embed_resources(effort_motion ${EFFORT_SKELETONS})
effort_sources(data_sources data/*.cpp)
effort_area(data SOURCES ${data_sources} DEPS motion)
effort_sources(sweep_sources sweep/*.cpp)
effort_area(sweep SOURCES ${sweep_sources} DEPS motion)
# The Slurm scripts a sweep submits, as templates beside the code that fills them.
file(GLOB EFFORT_SLURM_TEMPLATES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/sweep/slurm/*.sh)
effort_embed_resources(effort_sweep ${EFFORT_SLURM_TEMPLATES})
# Evaluation is two libraries in one folder: its scores, statistics, plots and reports need no
# model (the sanitizer build tests them), its protocols sample through a run.
effort_sources(eval_sources eval/*.cpp)
set(eval_protocol_sources ${eval_sources})
list(FILTER eval_sources EXCLUDE REGEX "(_protocol|/evaluator_[a-z_]+)\\.cpp$")
list(FILTER eval_protocol_sources INCLUDE REGEX "(_protocol|/evaluator_[a-z_]+)\\.cpp$")
effort_area(eval_scores FOLDER eval SOURCES ${eval_sources} DEPS data)

# The LibTorch areas. diffusion builds the precompiled header the others reuse (EffortTorch.cmake).
effort_sources(diffusion_sources diffusion/*.cpp)
effort_area(diffusion TORCH SOURCES ${diffusion_sources} DEPS core)
effort_sources(model_sources model/*.cpp)
# BLAS itself (libblas.so.3, the OpenBLAS LibTorch runs on): batched_matmul calls sgemm directly.
effort_area(model TORCH SOURCES ${model_sources} DEPS core LIBS blas)
effort_sources(run_sources run/*.cpp)
effort_area(run TORCH SOURCES ${run_sources} DEPS data)
effort_sources(sampling_sources sampling/*.cpp)
effort_area(sampling TORCH SOURCES ${sampling_sources} DEPS diffusion model run)
effort_sources(train_sources train/*.cpp)
effort_area(train TORCH SOURCES ${train_sources} DEPS sampling)
effort_sources(distributed_sources distributed/*.cpp)
effort_area(distributed TORCH SOURCES ${distributed_sources} DEPS train)
effort_area(eval TORCH SOURCES ${eval_protocol_sources} DEPS sampling eval_scores)
# The conformance kit: each plugin kind's contract, checked on any registered plugin.
effort_sources(plugin_testing_sources plugin_testing/*.cpp)
effort_area(plugin_testing TORCH SOURCES ${plugin_testing_sources} DEPS model distributed)

# The aggregates: each area's usage requirements and its objects, once, plus the checkout's root
# for the consumers, whose own headers (plugins/..., services/...) are found from there. The
# *_api ones carry the usage requirements alone: a library (the plugins, the services) compiles
# against them, and the program that links it takes the objects once, from the aggregates or
# from the SDK's shared library (tools/CMakeLists.txt).
function(effort_aggregate name areas)
  add_library(${name} INTERFACE)
  add_library(${name}_api INTERFACE)
  target_link_libraries(${name} INTERFACE effort_source_root)
  target_link_libraries(${name}_api INTERFACE effort_source_root)
  foreach(area ${areas})
    target_link_libraries(${name} INTERFACE ${area} $<TARGET_OBJECTS:${area}>)
    target_link_libraries(${name}_api INTERFACE ${area})
  endforeach()
endfunction()
get_property(torch_free GLOBAL PROPERTY EFFORT_TORCH_FREE_AREAS)
get_property(torch_areas GLOBAL PROPERTY EFFORT_TORCH_AREAS)
effort_aggregate(effort_framework "${torch_free}")
effort_aggregate(effort_torch "${torch_areas}")
target_link_libraries(effort_torch INTERFACE effort_framework)
target_link_libraries(effort_torch_api INTERFACE effort_framework_api)
set_property(GLOBAL PROPERTY EFFORT_AREAS ${torch_free} ${torch_areas})
