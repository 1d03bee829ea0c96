# exo::validate: the requirement loader's errors and the judge on small synthetic bus logs
# (unit), and exo-validate on exo-controller over vcan (exo_validate_vcan, label vcan).
add_executable(exo_validate_tests requirements_test.cpp judge_test.cpp)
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
