# Simulator bus suite: exo::sim's device emulators and exo-sim.
#  - exo_simbus_tests (label unit): drive plant, RFT sensor device, bus load, the SYNC barrier
#    of several buses, lock-step determinism with a real master on a VirtualBus, ground truth,
#    configuration errors.
#  - exo_simbus_vcan (label vcan): exo-sim on vcan0 brought up by exo-bringup; candump shows
#    TPDO1 of every drive after every SYNC.
#  - exo_sim_cli_errors: exo-sim's own error messages for a bad scenario / configuration.
#  - fault_test.cpp (in exo_simbus_tests): every injected fault and the drives' reactions
#    (EMCY, Fault, I²t over-current, 0x6007) from the frames on a VirtualBus.
file(GLOB EXO_SIMBUS_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(exo_simbus_tests ${EXO_SIMBUS_TEST_SOURCES})
target_link_libraries(exo_simbus_tests PRIVATE exo::sim exo::hil exo::model exo::controller GTest::gmock
                                               GTest::gtest GTest::gtest_main)
target_compile_definitions(exo_simbus_tests PRIVATE EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
exo_target_warnings(exo_simbus_tests)
gtest_discover_tests(exo_simbus_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "unit")

add_test(NAME exo_sim_cli_errors
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_errors.sh $<TARGET_FILE:exo_sim_bin>
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(exo_sim_cli_errors PROPERTIES LABELS "unit" TIMEOUT 120)

include(${PROJECT_SOURCE_DIR}/tests/vcan/VcanTest.cmake)
exo_add_vcan_test(NAME exo_simbus_vcan
                  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sim_bringup_vcan.sh
                          $<TARGET_FILE:exo_sim_bin> $<TARGET_FILE:exo_bringup> ${PROJECT_SOURCE_DIR}
                  TIMEOUT 300)

# The drives walked through their CiA 402 states by can-utils cansend, an injected EMCY fault
# and its reset, checked from candump -L (docs/simulator.md "Verification").
exo_add_vcan_test(NAME exo_sim_cia402_cansend_vcan
                  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sim_cia402_cansend_vcan.sh
                          $<TARGET_FILE:exo_sim_bin> ${PROJECT_SOURCE_DIR}
                  TIMEOUT 400)

# exo-sim's real-time factor in lock-step against a trivial SYNC source (exo-lockstep-sync) at
# 80 Hz and 1 kHz; prints figures, never fails on slowness (label bench).
exo_add_vcan_test(NAME exo_sim_rtf_bench
                  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/bench-sim-rtf
                          --sim $<TARGET_FILE:exo_sim_bin>
                          --sync $<TARGET_FILE:exo_lockstep_sync> --runs 3 --cycles 400
                  LABELS bench
                  TIMEOUT 900)

# Mixed HIL: WR3 played by exo-drive-emu (a separate process, the "real" drive), the other eight
# emulated by exo-sim, exo-controller in lock-step over all nine (docs/simulator.md "Mixed HIL").
exo_add_vcan_test(NAME exo_sim_mixed_hil_vcan
                  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mixed_hil_vcan.sh
                          $<TARGET_FILE:exo_sim_bin> $<TARGET_FILE:exo_drive_emu>
                          $<TARGET_FILE:exo_controller_bin> ${PROJECT_SOURCE_DIR}
                  TIMEOUT 300)
