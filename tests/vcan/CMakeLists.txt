# Tests on real SocketCAN (label `vcan`), each run whole inside one scripts/vcan-run: natively
# where the kernel has vcan, else in one User-Mode Linux boot per test. exo_add_vcan_test() is
# defined in VcanTest.cmake, which other suites include as
#   include(${PROJECT_SOURCE_DIR}/tests/vcan/VcanTest.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/VcanTest.cmake)

# SocketCanChannel: round trips (classic, extended, RTR, FD), filters, error frames and bus
# state, kernel timestamps, down interfaces, the poller, 10000 frames in order, allocation-free
# real-time calls. One add_test for the whole binary, so UML boots once.
add_executable(exo_socketcan_tests socketcan_channel_test.cpp)
target_link_libraries(exo_socketcan_tests PRIVATE exo::hil exo_test_allocation_counter GTest::gtest GTest::gtest_main
                                                  Threads::Threads)
exo_target_warnings(exo_socketcan_tests)
exo_add_vcan_test(NAME exo_socketcan_tests COMMAND exo_socketcan_tests TIMEOUT 300)

# can-utils cross-check: SocketCanChannel <-> candump / cansend / cangen, byte for byte.
add_executable(exo_vcan_probe vcan_probe.cpp)
target_link_libraries(exo_vcan_probe PRIVATE exo::hil)
exo_target_warnings(exo_vcan_probe)
exo_add_vcan_test(NAME exo_vcan_canutils_crosscheck
                  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/canutils_crosscheck.sh
                          $<TARGET_FILE:exo_vcan_probe>
                  TIMEOUT 180)

# canplayer replays a log written by our CandumpWriter; SocketCanChannel receives every frame in
# order, byte for byte, and candump -l writes back the same text.
add_executable(exo_vcan_replay replay_check.cpp)
target_link_libraries(exo_vcan_replay PRIVATE exo::hil)
exo_target_warnings(exo_vcan_replay)
exo_add_vcan_test(NAME exo_vcan_canplayer_replay
                  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/canplayer_replay.sh
                          $<TARGET_FILE:exo_vcan_replay>
                  TIMEOUT 180)

# An emulated drive answers cansend's SDO uploads (0x1000 expedited, 0x1008 segmented, an absent
# object aborted) and candump -l captures the exchange, which exo-candecode reads.
exo_add_vcan_test(NAME exo_vcan_drive_canutils
                  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/drive_canutils.sh
                          $<TARGET_FILE:exo_drive_emu> $<TARGET_FILE:exo_candecode>
                          ${PROJECT_SOURCE_DIR}
                  TIMEOUT 180)
