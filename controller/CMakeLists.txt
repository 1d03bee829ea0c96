# exo::controller: the controller library: the control law (law/), signals (signals/), the safety
# supervisor (safety/) and the runtime (runtime/: the hardware interface over CAN, the cycle,
# the signal log), on the shared rigid-body model exo::model. Must not link Bullet or anything
# under sim/.
find_package(yaml-cpp REQUIRED)

file(GLOB EXO_CONTROLLER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/src/*/*.cpp)
add_library(exo_controller ${EXO_CONTROLLER_SOURCES})
add_library(exo::controller ALIAS exo_controller)
target_include_directories(exo_controller PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
# Imported targets: their include directories are SYSTEM, so their warnings do not count.
target_link_libraries(exo_controller PUBLIC exo::model exo::hil exo::support)
target_compile_features(exo_controller PUBLIC cxx_std_20)
exo_target_warnings(exo_controller)

# exo-controller: the controller binary (runtime/: bus, cycle, log; docs/controller.md). It runs
# unchanged on exo-sim over vcan and on the real exoskeleton; it must link neither Bullet nor
# exo::sim (tests/controller/runtime checks the built file).
add_executable(exo_controller_bin tools/exo_controller.cpp)
set_target_properties(exo_controller_bin PROPERTIES OUTPUT_NAME exo-controller)
target_link_libraries(exo_controller_bin PRIVATE exo::controller exo::cli)
exo_target_warnings(exo_controller_bin)


if(EXO_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
