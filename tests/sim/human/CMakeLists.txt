# Human suite: the simulated human's tasks, inverse kinematics, scenario files
# and motor model, and the human arm alone in Bullet tracking every scenario of
# config/scenarios/.
file(GLOB EXO_HUMAN_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(exo_human_tests ${EXO_HUMAN_TEST_SOURCES})
target_link_libraries(exo_human_tests PRIVATE exo::sim exo::model GTest::gmock GTest::gtest
                                              GTest::gtest_main)
target_compile_definitions(exo_human_tests PRIVATE EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
exo_target_warnings(exo_human_tests)
gtest_discover_tests(exo_human_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "unit")
