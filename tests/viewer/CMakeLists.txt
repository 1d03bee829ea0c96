# exo-view's tests (label viewer; docs/viewer.md "Tests"):
#  - viewer.decimate: the plots' min/max decimation (node's test runner);
#  - viewer.export: exo-view-export on the recorded fixture and on broken copies of it (messages
#    with file, line, column and what was expected);
#  - viewer.browser_run / _ghost / _hand_task: the built page in Debian's headless chromium
#    (puppeteer-core): scrubbed joint angles, strap arrows, plot point counts, the task's
#    reference, a screenshot that is not blank; the ghost run's translucent bodies and overlaid
#    series; the traced circle's reference path and markers (trace_circle). The screenshots land
#    in BUILD/tests/viewer/shots (docs/img/viewer-*.png are copies of them);
#  - viewer.fixture_columns_vcan (labels vcan, viewer): a fresh closed loop writes the fixtures'
#    columns, so the recorded fixtures cannot rot.
# Fixtures: tests/viewer/fixtures/README.md says how they were recorded.
find_program(EXO_NODE_FOR_TESTS node)
set(viewer_fixtures ${CMAKE_CURRENT_SOURCE_DIR}/fixtures)
set(viewer_work ${CMAKE_CURRENT_BINARY_DIR}/work)
set(viewer_env "EXO_MAKE_ARM=$<TARGET_FILE:exo-make-arm>")

add_test(NAME viewer.decimate
         COMMAND ${EXO_NODE_FOR_TESTS} --test ${CMAKE_CURRENT_SOURCE_DIR}/decimate_test.mjs)
add_test(NAME viewer.export
         COMMAND ${EXO_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/export_errors_test.py
                 ${viewer_fixtures}/elbow_flexion-bas+fcm ${viewer_work}/export)
# viewer_browser_test(NAME RUN [GHOST]): the page on fixture RUN (and GHOST as the ghost run).
function(viewer_browser_test name run)
  set(ghost)
  if(ARGC GREATER 2)
    set(ghost --ghost ${viewer_fixtures}/${ARGV2})
  endif()
  add_test(NAME viewer.browser_${name}
           COMMAND ${EXO_NODE_FOR_TESTS} ${CMAKE_CURRENT_SOURCE_DIR}/browser_test.mjs
                   --dist ${EXO_VIEW_DIST} --work ${viewer_work}/${name}
                   --out ${CMAKE_CURRENT_BINARY_DIR}/shots --shot viewer-${name}.png
                   --run ${viewer_fixtures}/${run} ${ghost})
  set_tests_properties(viewer.browser_${name} PROPERTIES TIMEOUT 180)
endfunction()
viewer_browser_test(run elbow_flexion-bas+fcm)
viewer_browser_test(ghost elbow_flexion-bas+fcm elbow_flexion-ff)
viewer_browser_test(hand_task trace_circle-bas+fcm)
set_tests_properties(viewer.decimate viewer.export viewer.browser_run viewer.browser_ghost
                     viewer.browser_hand_task
                     PROPERTIES LABELS "viewer" ENVIRONMENT "${viewer_env}")

include(${PROJECT_SOURCE_DIR}/tests/vcan/VcanTest.cmake)
exo_add_vcan_test(NAME viewer.fixture_columns_vcan
                  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fixture_columns_vcan.sh
                          $<TARGET_FILE:exo_sim_bin> $<TARGET_FILE:exo_controller_bin>
                          $<TARGET_FILE:exo_candecode> ${PROJECT_SOURCE_DIR}
                  COUNT 1 TIMEOUT 300 LABELS viewer)
