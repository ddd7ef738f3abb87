# Everything an experiment names by `type:`. OBJECT library so that every static registrar is
# linked into each binary (tests/unit/plugins_present_test.cpp checks the expected names).
file(GLOB_RECURSE EFFORT_PLUGIN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(effort_plugins OBJECT ${EFFORT_PLUGIN_SOURCES})
target_link_libraries(effort_plugins PUBLIC effort_framework)
file(GLOB_RECURSE EFFORT_PRESETS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.yaml)
effort_embed_resources(effort_plugins ${EFFORT_PRESETS})
