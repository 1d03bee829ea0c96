# Signals suite: exo::controller's signal chain (tare, Butterworth low-pass, differentiation;
# controller/src/signals). The shared allocation counter
# (tests/testing) replaces operator new in this executable so the real-time calls can be shown not to allocate.
file(GLOB EXO_SIGNALS_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(exo_signals_tests ${EXO_SIGNALS_TEST_SOURCES})
target_link_libraries(exo_signals_tests PRIVATE exo::controller exo_test_allocation_counter GTest::gtest GTest::gtest_main)
target_compile_definitions(exo_signals_tests PRIVATE EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
exo_target_warnings(exo_signals_tests)
gtest_discover_tests(exo_signals_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "unit")
