# Control-law suite (issue 5, items 4-8): classification, BAS, FCM/IDM, friction and dynamics
# feed-forward, the five methods, their configuration, and a closed loop against the model
# strapped to a fixed arm. Reuses the allocation counter of the vcan suite (it replaces the
# global operator new of this test binary).
file(GLOB EXO_LAW_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(exo_law_tests ${EXO_LAW_TEST_SOURCES} ${PROJECT_SOURCE_DIR}/tests/vcan/alloc_counter.cpp)
target_include_directories(exo_law_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/vcan)
target_link_libraries(exo_law_tests PRIVATE exo::controller GTest::gmock GTest::gtest
                                            GTest::gtest_main)
target_compile_definitions(exo_law_tests PRIVATE EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
exo_target_warnings(exo_law_tests)
gtest_discover_tests(exo_law_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "unit")
