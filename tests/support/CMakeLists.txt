# Support suite: exo::support's YAML configuration reader and number formatting.
file(GLOB EXO_SUPPORT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(exo_support_tests ${EXO_SUPPORT_TEST_SOURCES})
target_link_libraries(exo_support_tests PRIVATE exo::support GTest::gtest GTest::gtest_main)
target_include_directories(exo_support_tests PRIVATE ${PROJECT_SOURCE_DIR}/tests/testing)  # scratch_dir.hpp
exo_target_warnings(exo_support_tests)
gtest_discover_tests(exo_support_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "unit")
