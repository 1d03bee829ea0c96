# Model suite: exo::model's URDF loading, kinematics and dynamics, the human arm generator, the
# exoskeleton URDF, and the cross-check against Bullet (exo::sim's multibody builder).
file(GLOB EXO_MODEL_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(exo_model_tests ${EXO_MODEL_TEST_SOURCES})
target_link_libraries(exo_model_tests PRIVATE exo::model exo::sim exo_test_allocation_counter GTest::gmock GTest::gtest
                                              GTest::gtest_main)
target_compile_definitions(exo_model_tests PRIVATE EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           EXO_MAKE_ARM="$<TARGET_FILE:exo-make-arm>"
                           EXO_KINEMATICS="$<TARGET_FILE:exo-kinematics>")
add_dependencies(exo_model_tests exo-make-arm exo-kinematics)
exo_target_warnings(exo_model_tests)
gtest_discover_tests(exo_model_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "unit")

# The checked-in exoskeleton URDF is what its generator (with the mass budget) writes.
add_test(NAME ExoskeletonUrdf.UpToDateWithMassBudget
         COMMAND ${EXO_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/make_exoskeleton_urdf --check)
set_tests_properties(ExoskeletonUrdf.UpToDateWithMassBudget PROPERTIES LABELS "unit")

# The picture script runs on the checked-in URDFs and writes a PNG.
add_test(NAME DrawChain.WritesPng
         COMMAND ${EXO_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/draw_chain
                 --output ${CMAKE_CURRENT_BINARY_DIR}/draw_chain_test.png --check-png)
set_tests_properties(DrawChain.WritesPng PROPERTIES LABELS "unit")
