# Fault reactions proven on the bus (design brief, Safety; tests/faults/README.md): exo-sim
# injects a fault (emcy, drive_silent, sensor_silent, sensor_stuck, bus_off) or exo-controller gets SIGINT,
# in lock-step over vcan0, and the candump -L capture shows the supervisor's reaction within
# docs/safety.md's number of cycles. Label vcan.
include(${PROJECT_SOURCE_DIR}/tests/vcan/VcanTest.cmake)
exo_add_vcan_test(NAME exo_faults_vcan
                  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/faults_vcan.sh
                          $<TARGET_FILE:exo_sim_bin> $<TARGET_FILE:exo_controller_bin>
                          ${PROJECT_SOURCE_DIR}
                  COUNT 1
                  TIMEOUT 330)
# Issue 13's faults (one requirement each, docs/safety.md "Fault reaction requirements"): RPDO
# loss, TPDO delay / duplicate / wrong length, drive reboot, sensor drift and swap, a joint in
# its hard stop, the person's jerk. sensor_swap is a known finding (XFAIL, README).
exo_add_vcan_test(NAME exo_faults_issue13_vcan
                  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/faults_vcan.sh
                          $<TARGET_FILE:exo_sim_bin> $<TARGET_FILE:exo_controller_bin>
                          ${PROJECT_SOURCE_DIR} rpdo_loss tpdo_delay tpdo_duplicate tpdo_length
                          drive_reboot sensor_drift sensor_swap hard_stop jerk
                  COUNT 1
                  TIMEOUT 540)
