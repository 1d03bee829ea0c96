# cmake -DNODE=... -DVIEWER=... -DDIST=... -DSTAMP=... -P bundle.cmake: bundles the page when the
# npm packages are installed; otherwise says how to get them and writes no stamp (so the next
# build tries again).
if(NOT NODE OR NOT EXISTS ${VIEWER}/node_modules/esbuild/package.json)
  message(STATUS "exo-view: not built: ${VIEWER}/node_modules has no esbuild (scripts/setup runs "
                 "npm ci in viewer/); the viewer tests will fail until it is there")
  return()
endif()
execute_process(COMMAND ${NODE} ${VIEWER}/build.mjs ${DIST} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "exo-view: node ${VIEWER}/build.mjs failed (exit ${rc})")
endif()
file(TOUCH ${STAMP})
