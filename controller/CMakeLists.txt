# exo::controller: the controller library: the rigid-body model (src/model/: URDF loading with
# urdfdom, exoskeleton segment-length configuration, the per-subject human arm generator,
# kinematics/dynamics on Eigen), the control law (law/), signals (signals/), the safety
# supervisor (safety/) and the runtime (runtime/: the hardware interface over CAN, the cycle,
# the signal log). Must not link Bullet or anything under sim/.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(urdfdom REQUIRED)
find_package(yaml-cpp REQUIRED)

file(GLOB EXO_CONTROLLER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/*/*.cpp)
add_library(exo_controller ${EXO_CONTROLLER_SOURCES})
add_library(exo::controller ALIAS exo_controller)
target_include_directories(exo_controller PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
# Imported targets: their include directories are SYSTEM, so their warnings do not count.
target_link_libraries(exo_controller PUBLIC exo::hil Eigen3::Eigen urdfdom::urdfdom_model
                                     PRIVATE yaml-cpp)
target_compile_features(exo_controller PUBLIC cxx_std_20)
exo_target_warnings(exo_controller)

# exo-controller: the controller binary (runtime/: bus, cycle, log; docs/controller.md). It runs
# unchanged on exo-sim over vcan and on the real exoskeleton; it must link neither Bullet nor
# exo::sim (tests/controller checks the built file).
add_executable(exo_controller_bin tools/exo_controller.cpp)
set_target_properties(exo_controller_bin PROPERTIES OUTPUT_NAME exo-controller)
target_link_libraries(exo_controller_bin PRIVATE exo::controller)
exo_target_warnings(exo_controller_bin)

add_executable(exo-make-arm tools/make_arm.cpp)
target_link_libraries(exo-make-arm PRIVATE exo::controller)
exo_target_warnings(exo-make-arm)

if(EXO_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
