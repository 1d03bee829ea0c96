# exo::sim: the physics side. So far the URDF -> Bullet btMultiBody builder the simulator is
# built on (double-precision Bullet from `pkg-config bullet-float64`, which also defines
# BT_USE_DOUBLE_PRECISION for every user through the imported target).
find_package(PkgConfig REQUIRED)
pkg_check_modules(BULLET64 REQUIRED IMPORTED_TARGET bullet-float64)
find_package(urdfdom REQUIRED)
find_package(yaml-cpp REQUIRED)

file(GLOB EXO_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(exo_sim ${EXO_SIM_SOURCES})
add_library(exo::sim ALIAS exo_sim)
target_include_directories(exo_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
# Imported targets: their include directories are SYSTEM, so Bullet's warnings do not count.
target_link_libraries(exo_sim PUBLIC PkgConfig::BULLET64 urdfdom::urdfdom_model)
target_compile_features(exo_sim PUBLIC cxx_std_20)
exo_target_warnings(exo_sim)
# The human model (src/human_*.cpp): tasks, inverse kinematics and the motor model use
# exo::model's rigid-body model of the generated arm; scenarios are read with yaml-cpp.
target_link_libraries(exo_sim PUBLIC exo::model exo::support)

if(EXO_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()

# Device emulators (src/device_*.cpp) put the physics on the bus through exo::hil; the exo-sim
# binary lives in tools/.
target_link_libraries(exo_sim PUBLIC exo::hil)
add_subdirectory(tools)

# The joint constraint solver's small fixed-size loops (3-vectors, 9 x 9 factors) run every
# sub-step; -O3 unrolls them (134 k -> 131 k instructions per full-scene step, scripts/bench-sim-step
# --instructions). Same IEEE results: no fast-math, and x86-64 has no FMA contraction here. The
# adapter, its mass matrix (with the shared CRBA, a header of exo::model) and the numeric solver.
set_source_files_properties(src/joint_constraint_solver.cpp src/multibody_mass_matrix.cpp
                            src/box_constrained_solver.cpp PROPERTIES COMPILE_OPTIONS -O3)
