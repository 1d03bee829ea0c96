# The closed loop's I/O over real SocketCAN (label `vcan`, through scripts/vcan-run):
# - the bus logs exo-sim and exo-controller write themselves equal candump's capture of the same
#   run (a bus log without a third process);
# - two loops side by side on vcan0 and vcan1, each seeing only its own frames (parallel runs);
# - determinism (two runs byte-identical, exo-candiff) and replaying a log to the controller.
include(${PROJECT_SOURCE_DIR}/tests/vcan/VcanTest.cmake)

exo_add_vcan_test(NAME exo_loop_buslog_matches_candump
                  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/buslog_matches_candump.sh
                          $<TARGET_FILE:exo_sim_bin> $<TARGET_FILE:exo_controller_bin>
                          ${PROJECT_SOURCE_DIR}
                  COUNT 1 TIMEOUT 300)
exo_add_vcan_test(NAME exo_loop_parallel_loops
                  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/parallel_loops.sh
                          $<TARGET_FILE:exo_sim_bin> $<TARGET_FILE:exo_controller_bin>
                          ${PROJECT_SOURCE_DIR}
                  COUNT 2 TIMEOUT 420)

# Determinism end to end: two closed-loop runs with the same seed are byte-identical from the
# first enabled cycle (exo-candiff exit 0); a run with one law gain changed is not (exit 1).
exo_add_vcan_test(NAME exo_determinism_vcan
                  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/determinism_vcan.sh
                          $<TARGET_FILE:exo_sim_bin> $<TARGET_FILE:exo_controller_bin>
                          $<TARGET_FILE:exo_candecode> $<TARGET_FILE:exo_candiff>
                          ${PROJECT_SOURCE_DIR}
                  COUNT 1 TIMEOUT 900)
# A recorded run's device frames replayed with canplayer (scripts/replay-devices) to a fresh
# exo-controller: it completes, and its frames equal the recorded ones (exo-candiff exit 0).
exo_add_vcan_test(NAME exo_replay_controller_vcan
                  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/replay_controller_vcan.sh
                          $<TARGET_FILE:exo_sim_bin> $<TARGET_FILE:exo_controller_bin>
                          $<TARGET_FILE:exo_candecode> $<TARGET_FILE:exo_candiff>
                          ${PROJECT_SOURCE_DIR}
                  COUNT 1 TIMEOUT 600)

# The soak (scripts/soak, docs/soak.md). Its judge on hand-made run folders (label unit): a clean
# run passes, and a leak, fd growth, a missed frame, a supervisor event, a master loss, a dead
# process or a short run each fail it. The CI soak over vcan (labels vcan, soak): 600 s simulated
# at 80 Hz (48 000 lock-step cycles, about 1 min of wall time on the 2-core machine),
# sampled every second; exit 0 only if the run passed. Its files stay in the build tree
# (tests/loop/soak/: samples.csv, summary.txt, soak.png).
add_test(NAME exo_soak_analyse
         COMMAND ${EXO_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/soak_analyse_test.py)
set_tests_properties(exo_soak_analyse PROPERTIES LABELS "unit;soak" TIMEOUT 120)
exo_add_vcan_test(NAME exo_soak_short_vcan
                  COMMAND env EXO_SIM=$<TARGET_FILE:exo_sim_bin>
                          EXO_CONTROLLER=$<TARGET_FILE:exo_controller_bin>
                          bash ${PROJECT_SOURCE_DIR}/scripts/soak --short --no-build
                          --out ${CMAKE_CURRENT_BINARY_DIR}/soak
                  COUNT 1 TIMEOUT 300 LABELS soak)
