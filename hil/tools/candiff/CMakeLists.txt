# exo-candiff: two candump logs compared per CAN id and cycle by cycle from the first enabled
# cycle. The engine (candiff.hpp) is a library of its own so that its unit tests link it.
add_library(exo_candiff_core STATIC candiff.cpp)
target_include_directories(exo_candiff_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(exo_candiff_core PUBLIC exo::hil)
exo_target_warnings(exo_candiff_core)

add_executable(exo_candiff main.cpp)
set_target_properties(exo_candiff PROPERTIES OUTPUT_NAME exo-candiff)
target_link_libraries(exo_candiff PRIVATE exo_candiff_core exo::cli)
exo_target_warnings(exo_candiff)
install(TARGETS exo_candiff RUNTIME DESTINATION bin)

if(EXO_BUILD_TESTS)
  # The engine on hand-written logs (CandiffTest.*).
  add_executable(exo_candiff_tests candiff_test.cpp)
  target_link_libraries(exo_candiff_tests PRIVATE exo_candiff_core GTest::gtest GTest::gmock
                                                  GTest::gtest_main)
  exo_target_warnings(exo_candiff_tests)
  gtest_discover_tests(exo_candiff_tests DISCOVERY_TIMEOUT 30 PROPERTIES LABELS "unit")

  # The tool on the logs of testdata/: exit status and the report's lines.
  set(data ${CMAKE_CURRENT_SOURCE_DIR}/testdata)
  function(exo_candiff_cli_test name rc regex)
    add_test(NAME exo_candiff_cli_${name}
             COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:exo_candiff> -DEXPECT_RC=${rc}
                     "-DEXPECT_REGEX=${regex}" "-DARGS=${ARGN}"
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.cmake)
    set_tests_properties(exo_candiff_cli_${name} PROPERTIES LABELS "unit")
  endfunction()
  exo_candiff_cli_test(identical 0
    "verdict: identical: 6 cycles byte-identical from the first enabled cycle \\(A SYNC 2, B SYNC 3\\)"
    --bus-map ${data}/two_drives.yaml ${data}/run_a.log ${data}/run_b_same.log)
  exo_candiff_cli_test(divergent 1
    "first divergent cycle: 3 from the first enabled cycle \\(0 = that cycle\\): A SYNC 5 \\(line 24\\), B SYNC 6 \\(line 26\\)\n  206 RPDO1 node 6 \\(EL2\\): A 0F00FAFF \\(line 28\\), B 0F00F9FF \\(line 30\\)"
    --bus-map ${data}/two_drives.yaml ${data}/run_a.log ${data}/run_b_gain.log)
  exo_candiff_cli_test(corrupt 2 "exo-candiff: .*run_corrupt.log:7: "
    --bus-map ${data}/two_drives.yaml ${data}/run_a.log ${data}/run_corrupt.log)
  exo_candiff_cli_test(missing 2 "exo-candiff: .*no_such.log: \\(file\\): does not exist \\(a candump log\\)"
    --bus-map ${data}/two_drives.yaml ${data}/run_a.log ${data}/no_such.log)
  exo_candiff_cli_test(usage 2 "exo-candiff: B is required|B.* required" ${data}/run_a.log)
  exo_candiff_cli_test(help 0 "usage: exo-candiff \\[--bus-map FILE\\] A.log B.log.*0x701\\.\\.0x77F"
    --help)
endif()
