# The engine, as one OBJECT library: its self-registering pieces (config sections) must never be
# dropped by the linker, and it knows no concrete plugin.
file(GLOB EFFORT_FRAMEWORK_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/core/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/motion/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/data/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sweep/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/eval/*.cpp)
# Evaluation protocols sample through the run's model and the evaluator is a model: they belong
# with the LibTorch parts.
list(FILTER EFFORT_FRAMEWORK_SOURCES EXCLUDE REGEX "(_protocol|/evaluator_[a-z_]+)\\.cpp$")
add_library(effort_framework OBJECT ${EFFORT_FRAMEWORK_SOURCES})
target_link_libraries(effort_framework PUBLIC effort_build_options yaml-cpp nlohmann_json::nlohmann_json Boost::headers
  LibArchive::LibArchive ZLIB::ZLIB PNG::PNG GIF::GIF Threads::Threads)
file(GLOB EFFORT_SKELETONS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/motion/skeletons/*.yaml)
effort_embed_resources(effort_framework ${EFFORT_SKELETONS})

# The LibTorch parts of the engine, behind one precompiled header: diffusion < model < run (the run
# folder and its checkpoints) < train, distributed, sampling (a run as a generator) < eval.
file(GLOB EFFORT_TORCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/diffusion/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/model/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/run/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/train/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/distributed/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/sampling/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/eval/*_protocol.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/eval/evaluator_*.cpp)
add_library(effort_torch OBJECT ${EFFORT_TORCH_SOURCES})
# BLAS itself (libblas.so.3, the OpenBLAS LibTorch runs on): batched_matmul calls sgemm directly.
target_link_libraries(effort_torch PUBLIC effort_framework blas)
effort_use_torch(effort_torch)
