# exo::validate: the requirement loader's errors and the judge on small synthetic bus logs
# (unit), and exo-validate on exo-controller over vcan (exo_validate_vcan, label vcan).
add_executable(exo_validate_tests requirements_test.cpp judge_test.cpp report_test.cpp)
target_link_libraries(exo_validate_tests PRIVATE exo::validate GTest::gtest GTest::gtest_main)
exo_target_warnings(exo_validate_tests)
gtest_discover_tests(exo_validate_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "unit")

include(${PROJECT_SOURCE_DIR}/tests/vcan/VcanTest.cmake)
# Both runs (default configuration: exit 0; unsafe configuration: exit 1 with SR-2 and SR-7
# failing, checked in the JUnit file). Under User-Mode Linux 2 x 7 runs, about 5 min.
exo_add_vcan_test(NAME exo_validate_vcan
                  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/validate_vcan.sh
                          $<TARGET_FILE:exo_validate_bin> $<TARGET_FILE:exo_controller_bin>
                          ${PROJECT_SOURCE_DIR}
                  COUNT 1 TIMEOUT 840)

# The command line: --help, and the usage and configuration errors (exit 2, naming what is
# wrong) before anything is started.
add_test(NAME ValidateHelp COMMAND exo_validate_bin --help)
set_tests_properties(ValidateHelp PROPERTIES LABELS "unit"
                     PASS_REGULAR_EXPRESSION "usage: exo-validate \\(--controller 'CMD' \\| --external\\)")
add_test(NAME ValidateNeedsAController COMMAND exo_validate_bin)
set_tests_properties(ValidateNeedsAController PROPERTIES LABELS "unit"
                     PASS_REGULAR_EXPRESSION "expected --controller 'CMD' or --external")
add_test(NAME ValidateControllerExcludesExternal
         COMMAND exo_validate_bin --controller true --external)
set_tests_properties(ValidateControllerExcludesExternal PROPERTIES LABELS "unit"
                     PASS_REGULAR_EXPRESSION "--controller excludes --external")
add_test(NAME ValidateBadRequirementFile
         COMMAND exo_validate_bin --external --requirements ${PROJECT_SOURCE_DIR}/config/sim.yaml)
set_tests_properties(ValidateBadRequirementFile PROPERTIES LABELS "unit"
                     PASS_REGULAR_EXPRESSION "sim.yaml:[0-9]+: [a-z_]+: unknown key \\(expected one of: cycle_period_us, defaults, requirements\\)")
add_test(NAME ValidateUnknownOnlyId
         COMMAND exo_validate_bin --external --only SR-99
                 --requirements ${PROJECT_SOURCE_DIR}/config/validation/default.yaml)
set_tests_properties(ValidateUnknownOnlyId PROPERTIES LABELS "unit"
                     PASS_REGULAR_EXPRESSION "--only: 'SR-99' is not a requirement of")

# Bad input refused before exo-sim or the controller starts (docs/architecture.md "Bad input"):
# the output paths, the controller's program, an exo-controller command's own --check, every
# case through `exo-sim --check`. Before 2026-12-24 each of these showed only after a case ran.
add_test(NAME ValidateChecksOutputPathsFirst
         COMMAND exo_validate_bin --controller true --junit /nonexistent/j.xml)
set_tests_properties(ValidateChecksOutputPathsFirst PROPERTIES LABELS "unit"
                     PASS_REGULAR_EXPRESSION "--junit: /nonexistent/j.xml: the folder /nonexistent does not exist")
add_test(NAME ValidateChecksTheControllerProgram
         COMMAND exo_validate_bin --controller "no-such-controller --x")
set_tests_properties(ValidateChecksTheControllerProgram PROPERTIES LABELS "unit"
                     PASS_REGULAR_EXPRESSION "--controller: 'no-such-controller --x': its program cannot be found or run")
add_test(NAME ValidateRunsTheControllersOwnCheck
         COMMAND exo_validate_bin --controller "$<TARGET_FILE:exo_controller_bin> --config /nonexistent.yaml")
set_tests_properties(ValidateRunsTheControllersOwnCheck PROPERTIES LABELS "unit"
                     PASS_REGULAR_EXPRESSION "exo-controller: /nonexistent.yaml: \\(file\\): does not exist")
add_test(NAME ValidateChecksEveryCaseWithExoSim
         COMMAND exo_validate_bin --controller true --sim $<TARGET_FILE:exo_sim_bin>
                 --sim-config ${PROJECT_SOURCE_DIR}/config)
set_tests_properties(ValidateChecksEveryCaseWithExoSim PROPERTIES LABELS "unit"
                     PASS_REGULAR_EXPRESSION "SR-1: exo-sim refuses the case: exo-sim: [^ ]*config: \\(file\\): is a folder")
