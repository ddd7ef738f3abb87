# The web studio's bundle (three.js and the page, by esbuild) into ${CMAKE_BINARY_DIR}/web, which
# `effort serve --http` serves. Built when node is present and `npm ci` has installed the pinned
# packages (tools/setup.sh runs it); otherwise the server says it was built without the page.
set(EFFORT_WEB_DIR ${CMAKE_BINARY_DIR}/web CACHE INTERNAL "The built web studio")
find_program(EFFORT_NODE node)
set(EFFORT_WEB_BUILT OFF CACHE INTERNAL "Whether the web studio is built")
if(EFFORT_NODE AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/node_modules/esbuild/package.json)
  file(GLOB EFFORT_WEB_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*)
  add_custom_command(
    OUTPUT ${EFFORT_WEB_DIR}/index.html ${EFFORT_WEB_DIR}/studio.js ${EFFORT_WEB_DIR}/studio.css
    COMMAND ${EFFORT_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/build.mjs --out ${EFFORT_WEB_DIR}
    DEPENDS ${EFFORT_WEB_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/build.mjs ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
    COMMENT "Bundling the web studio")
  add_custom_target(effort_web ALL DEPENDS ${EFFORT_WEB_DIR}/index.html ${EFFORT_WEB_DIR}/studio.js)
  set(EFFORT_WEB_BUILT ON CACHE INTERNAL "Whether the web studio is built")
  message(STATUS "web studio: bundled into ${EFFORT_WEB_DIR}")
else()
  message(STATUS "web studio: not built (needs node and 'npm ci' in ${CMAKE_CURRENT_SOURCE_DIR}; tools/setup.sh does both)")
endif()
