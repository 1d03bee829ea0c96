# exo-view (docs/viewer.md): the page, bundled by esbuild (viewer/build.mjs) into
# BUILD/viewer/dist as part of the default build (target exo_view) when viewer/node_modules holds
# the npm packages of viewer/package-lock.json (scripts/setup runs `npm ci` there). Without them
# the target says so and builds nothing; the viewer tests (tests/viewer, label viewer) then fail
# naming the missing page, so a machine without the packages cannot pass them by skipping.
find_program(EXO_NODE node)
set(EXO_VIEW_DIST ${CMAKE_CURRENT_BINARY_DIR}/dist CACHE INTERNAL "the built exo-view page")
file(GLOB exo_view_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*)
set(stamp ${CMAKE_CURRENT_BINARY_DIR}/exo_view.stamp)
add_custom_command(
  OUTPUT ${stamp}
  COMMAND ${CMAKE_COMMAND} -DNODE=${EXO_NODE} -DVIEWER=${CMAKE_CURRENT_SOURCE_DIR}
          -DDIST=${EXO_VIEW_DIST} -DSTAMP=${stamp} -P ${CMAKE_CURRENT_SOURCE_DIR}/bundle.cmake
  DEPENDS ${exo_view_sources} ${CMAKE_CURRENT_SOURCE_DIR}/build.mjs
          ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json ${CMAKE_CURRENT_SOURCE_DIR}/bundle.cmake
  COMMENT "exo-view: bundling the page into ${EXO_VIEW_DIST}"
  VERBATIM)
add_custom_target(exo_view ALL DEPENDS ${stamp})
