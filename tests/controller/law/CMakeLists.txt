# Control-law suite: classification, BAS, FCM/IDM, friction and dynamics
# feed-forward, the five methods, their configuration, and a closed loop against the model
# strapped to a fixed arm. Links the shared allocation counter (tests/testing: it replaces the
# global operator new of this test binary).
file(GLOB EXO_LAW_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(exo_law_tests ${EXO_LAW_TEST_SOURCES})
target_link_libraries(exo_law_tests PRIVATE exo::controller exo_test_allocation_counter GTest::gmock GTest::gtest
                                            GTest::gtest_main)
target_compile_definitions(exo_law_tests PRIVATE EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
exo_target_warnings(exo_law_tests)
gtest_discover_tests(exo_law_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "unit")
