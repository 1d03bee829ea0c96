file(GLOB EXO_HIL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(exo_hil_tests ${EXO_HIL_TEST_SOURCES})
target_link_libraries(exo_hil_tests PRIVATE exo::hil exo::cli exo_test_allocation_counter GTest::gtest GTest::gtest_main)
target_compile_definitions(exo_hil_tests PRIVATE
  EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}" EXO_GOLDEN_DIR="${PROJECT_SOURCE_DIR}/tests/golden")
exo_target_warnings(exo_hil_tests)
gtest_discover_tests(exo_hil_tests DISCOVERY_TIMEOUT 30 PROPERTIES LABELS "unit")
# The tests that run the code on more than one thread (the blocking SDO helpers against a slave
# on its own thread, VirtualBus between two threads) carry the label `threads` as well.
exo_label_threaded_tests(exo_hil_tests "^(SdoClientTest\\.BlockingHelpersWorkOverAVirtualBus|VirtualBusTest\\..*Thread.*)$")

# exo-drive-emu and exo-bringup: --check, and bad input refused before the interface is opened
# (docs/architecture.md "Bad input"). Needs no CAN.
add_test(NAME exo_hil_tools_check
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tools_check.sh $<TARGET_FILE:exo_drive_emu>
                 $<TARGET_FILE:exo_bringup> ${PROJECT_SOURCE_DIR} $<TARGET_FILE:exo_candecode>
                 $<TARGET_FILE:exo_candiff>)
set_tests_properties(exo_hil_tools_check PROPERTIES LABELS "unit" TIMEOUT 60)
