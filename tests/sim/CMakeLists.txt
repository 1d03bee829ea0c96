# Simulator suite: exo::sim's physics core (world, straps, F/T sensor model, joint
# drives) against independent references (exo::model's model, closed forms).
file(GLOB EXO_SIM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
list(REMOVE_ITEM EXO_SIM_TEST_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/box_constrained_solver_test.cpp)
add_executable(exo_sim_tests ${EXO_SIM_TEST_SOURCES})
target_link_libraries(exo_sim_tests PRIVATE exo::sim exo::model GTest::gmock GTest::gtest
                                            GTest::gtest_main)
target_compile_definitions(exo_sim_tests PRIVATE EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
exo_target_warnings(exo_sim_tests)
gtest_discover_tests(exo_sim_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "unit")

# The simulated person (sim/src/human_*, include/exo/sim/human) and the devices on the bus
# (sim/src/device_*, include/exo/sim/devices, exo-sim).
add_subdirectory(human)
add_subdirectory(devices)

# BoxConstrainedSolver is pure numerics: its tests build from its source with Eigen alone (no
# Bullet, no exo::sim library), which also keeps it Bullet-free.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
add_executable(exo_box_solver_tests box_constrained_solver_test.cpp
                                    ${PROJECT_SOURCE_DIR}/sim/src/box_constrained_solver.cpp)
target_include_directories(exo_box_solver_tests PRIVATE ${PROJECT_SOURCE_DIR}/sim/include)
target_link_libraries(exo_box_solver_tests PRIVATE Eigen3::Eigen exo_test_allocation_counter
                                                   GTest::gtest GTest::gtest_main)
target_compile_features(exo_box_solver_tests PRIVATE cxx_std_20)
exo_target_warnings(exo_box_solver_tests)
gtest_discover_tests(exo_box_solver_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "unit")
