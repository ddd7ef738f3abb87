# Everything an experiment names by `type:`. OBJECT libraries so that every static registrar is
# linked into each binary (tests check the expected names). Data plugins are torch-free; model
# plugins share the LibTorch precompiled header.
file(GLOB_RECURSE EFFORT_PLUGIN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/datasets/*.cpp)
add_library(effort_plugins OBJECT ${EFFORT_PLUGIN_SOURCES})
target_link_libraries(effort_plugins PUBLIC effort_framework_api)
file(GLOB_RECURSE EFFORT_PRESETS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.yaml)
effort_embed_resources(effort_plugins ${EFFORT_PRESETS})

file(GLOB_RECURSE EFFORT_TORCH_PLUGIN_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/conditioning/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/denoiser/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/text/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/vae/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/evaluator/*.cpp)
add_library(effort_torch_plugins OBJECT ${EFFORT_TORCH_PLUGIN_SOURCES})
# Debian's libstemmer (Snowball): the learned text encoder's optional stemming.
find_path(EFFORT_STEMMER_INCLUDE libstemmer.h REQUIRED)
find_library(EFFORT_STEMMER_LIBRARY stemmer REQUIRED)
target_include_directories(effort_torch_plugins PRIVATE ${EFFORT_STEMMER_INCLUDE})
target_link_libraries(effort_torch_plugins PUBLIC effort_torch_api ${EFFORT_STEMMER_LIBRARY})
effort_use_torch(effort_torch_plugins)
