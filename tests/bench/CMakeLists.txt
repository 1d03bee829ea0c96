# exo-bench (scripts/exo-bench, docs/experiments.md): its measures on a hand-made log (label
# unit) and the quick sweep on the real binaries over vcan (label vcan).
add_test(NAME BenchMetricsTest
         COMMAND ${EXO_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/metrics_test.py $<TARGET_FILE:exo-kinematics>)
set_tests_properties(BenchMetricsTest PROPERTIES LABELS "unit" TIMEOUT 60)
# scripts/tune-gains' procedure on known answers (label unit).
add_test(NAME TuningProcedureTest COMMAND ${EXO_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/tuning_test.py)
set_tests_properties(TuningProcedureTest PROPERTIES LABELS "unit" TIMEOUT 60)

include(${PROJECT_SOURCE_DIR}/tests/vcan/VcanTest.cmake)
exo_add_vcan_test(NAME exo_bench_quick_vcan
                  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/quick_vcan.sh
                          $<TARGET_FILE:exo_sim_bin> $<TARGET_FILE:exo_controller_bin>
                          $<TARGET_FILE:exo-kinematics> ${PROJECT_SOURCE_DIR}
                          $<TARGET_FILE:exo-fit-exoskeleton>
                  COUNT 1
                  TIMEOUT 400)
# The committed gains of config/controller_law.yaml are what scripts/tune-gains gives
# (docs/control-law.md "Tuning"): config/tuned_gains.json's choice, each group's stability bound
# and the performance term's choice around it rerun on the real binaries over vcan, two runs at
# a time on two interfaces.
exo_add_vcan_test(NAME exo_tuning_check_vcan
                  COMMAND ${EXO_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/tune-gains --check --inside
                          --jobs 2 --out ${CMAKE_CURRENT_BINARY_DIR}/tuning-check
                          --sim $<TARGET_FILE:exo_sim_bin>
                          --controller $<TARGET_FILE:exo_controller_bin>
                          --fit-tool $<TARGET_FILE:exo-fit-exoskeleton>
                  COUNT 2
                  TIMEOUT 900)
