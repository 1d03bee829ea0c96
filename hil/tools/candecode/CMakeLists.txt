# exo-candecode: candump log -> CANopen / CiA 402 / F/T sensor text.
add_executable(exo_candecode main.cpp)
set_target_properties(exo_candecode PROPERTIES OUTPUT_NAME exo-candecode)
target_link_libraries(exo_candecode PRIVATE exo::hil exo::cli)
exo_target_warnings(exo_candecode)
install(TARGETS exo_candecode RUNTIME DESTINATION bin)

if(EXO_BUILD_TESTS)
  # Golden test: decode tests/golden/cia402_decode.log and compare with expected_output.txt;
  # the log holds one corrupt line, so the exit status must be 1 with the line number on stderr.
  foreach(mode file stdin busmap)
    add_test(NAME CandecodeGolden_${mode}
             COMMAND ${CMAKE_COMMAND} -DTOOL=$<TARGET_FILE:exo_candecode> -DMODE=${mode} -DCORRUPT_LINE=25
                     -DBUS_MAP=${PROJECT_SOURCE_DIR}/config/can/bus_map.yaml
                     -DLOG=${PROJECT_SOURCE_DIR}/tests/golden/cia402_decode.log
                     -DEXPECTED=${CMAKE_CURRENT_SOURCE_DIR}/expected_output.txt
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/golden_test.cmake)
    set_tests_properties(CandecodeGolden_${mode} PROPERTIES LABELS "unit")
  endforeach()
  add_test(NAME CandecodeHelp COMMAND exo_candecode --help)
  set_tests_properties(CandecodeHelp PROPERTIES LABELS "unit"
                       PASS_REGULAR_EXPRESSION "usage: exo-candecode \\[--bus-map FILE\\] \\[LOG\\]")
  add_test(NAME CandecodeBadBusMap
           COMMAND exo_candecode --bus-map ${PROJECT_SOURCE_DIR}/config/can/exohil.dbc
                   ${PROJECT_SOURCE_DIR}/tests/golden/cia402_decode.log)
  set_tests_properties(CandecodeBadBusMap PROPERTIES LABELS "unit"
                       PASS_REGULAR_EXPRESSION "exohil.dbc")
endif()
