# Safety suite: exo::controller's safety supervisor (controller/src/safety). The shared allocation counter
# (tests/testing) replaces operator new in this executable so the real-time calls can be shown not to allocate.
file(GLOB EXO_SAFETY_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(exo_safety_tests ${EXO_SAFETY_TEST_SOURCES})
target_link_libraries(exo_safety_tests PRIVATE exo::controller exo_test_allocation_counter GTest::gtest GTest::gtest_main)
target_compile_definitions(exo_safety_tests PRIVATE EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
exo_target_warnings(exo_safety_tests)
gtest_discover_tests(exo_safety_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "unit")
