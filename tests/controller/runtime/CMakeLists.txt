# Controller runtime suite: docs/controller.md, "Verification".
#  - exo_controller_runtime_tests (label unit): ExoskeletonHardware against emulated drives and
#    sensors on a VirtualBus (bring-up, refusals, scaling, missing frames, safe state), the
#    controller configuration loader, the signal log (its writer thread: label `threads` too).
#  - exo_controller_cli_errors (label unit): exo-controller's own messages for bad
#    configurations (unknown method, missing gain, negative F_max, a node listed twice, ...).
#  - exo_controller_link (label unit): the binary links neither Bullet nor anything of exo::sim.
#  - exo_controller_bringup_vcan (label vcan): exo-controller against exo-drive-emu on vcan0: a
#    drive that does not boot, one with the wrong device type, one in Fault, a missing sensor.
#  - exo_controller_closed_loop_vcan (label vcan): exo-sim + exo-controller in lock-step, all
#    five methods and the passive baseline (scripts/closed-loop).
file(GLOB EXO_CONTROLLER_RUNTIME_TEST_SOURCES CONFIGURE_DEPENDS
     ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(exo_controller_runtime_tests ${EXO_CONTROLLER_RUNTIME_TEST_SOURCES})
target_link_libraries(exo_controller_runtime_tests PRIVATE exo::controller exo::hil exo_test_allocation_counter GTest::gtest
                                                           GTest::gtest_main)
target_compile_definitions(exo_controller_runtime_tests PRIVATE
                           EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
exo_target_warnings(exo_controller_runtime_tests)
gtest_discover_tests(exo_controller_runtime_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "unit")
# SignalLog's tests push from the test's thread while the writer thread drains: label `threads`.
exo_label_threaded_tests(exo_controller_runtime_tests "^SignalLogTest\\.")

add_test(NAME exo_controller_cli_errors
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_errors.sh
                 $<TARGET_FILE:exo_controller_bin> ${PROJECT_SOURCE_DIR})
set_tests_properties(exo_controller_cli_errors PROPERTIES LABELS "unit" TIMEOUT 120)

# The link closure of the exo-controller target as CMake sees it (every library reached through
# LINK_LIBRARIES / INTERFACE_LINK_LIBRARIES), written at configure time for the link test.
function(exo_collect_link_closure target out_var)
  set(seen "")
  set(todo ${target})
  while(todo)
    list(POP_FRONT todo t)
    if(t IN_LIST seen)
      continue()
    endif()
    list(APPEND seen ${t})
    if(TARGET ${t})
      get_target_property(aliased ${t} ALIASED_TARGET)
      if(aliased)
        list(APPEND todo ${aliased})
        continue()
      endif()
      get_target_property(type ${t} TYPE)
      set(props INTERFACE_LINK_LIBRARIES)
      if(NOT type STREQUAL "INTERFACE_LIBRARY")
        list(APPEND props LINK_LIBRARIES)
      endif()
      foreach(p IN LISTS props)
        get_target_property(libs ${t} ${p})
        if(libs)
          foreach(l IN LISTS libs)
            string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" l "${l}")
            if(NOT l MATCHES "^\\$<")
              list(APPEND todo ${l})
            endif()
          endforeach()
        endif()
      endforeach()
      if(type STREQUAL "STATIC_LIBRARY" OR type STREQUAL "SHARED_LIBRARY"
         OR type STREQUAL "OBJECT_LIBRARY")
        get_target_property(srcdir ${t} SOURCE_DIR)
        list(APPEND seen "source-dir:${srcdir}")
      endif()
    endif()
  endwhile()
  set(${out_var} ${seen} PARENT_SCOPE)
endfunction()
exo_collect_link_closure(exo_controller_bin EXO_CONTROLLER_CLOSURE)
string(REPLACE ";" "\n" closure_text "${EXO_CONTROLLER_CLOSURE}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/exo_controller_link_closure.txt "${closure_text}\n")

add_test(NAME exo_controller_link
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/link_check.sh $<TARGET_FILE:exo_controller_bin>
                 ${CMAKE_CURRENT_BINARY_DIR}/exo_controller_link_closure.txt ${PROJECT_SOURCE_DIR}
                 $<TARGET_FILE:exo_sim_bin>)
set_tests_properties(exo_controller_link PROPERTIES LABELS "unit" TIMEOUT 120)

include(${PROJECT_SOURCE_DIR}/tests/vcan/VcanTest.cmake)
exo_add_vcan_test(NAME exo_controller_bringup_vcan
                  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/bringup_refusals_vcan.sh
                          $<TARGET_FILE:exo_controller_bin> $<TARGET_FILE:exo_drive_emu>
                          ${PROJECT_SOURCE_DIR}
                  TIMEOUT 240)
# The tare measures zero load: after it, at rest, sensed = true strap force within 0.5 N
# (issue 17; docs/safety.md "The tare"); with a negative control (the old strapped-in tare).
exo_add_vcan_test(NAME exo_controller_tare_zero_load_vcan
                  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tare_zero_load_vcan.sh
                          $<TARGET_FILE:exo_sim_bin> $<TARGET_FILE:exo_controller_bin>
                          ${PROJECT_SOURCE_DIR}
                  TIMEOUT 420)
exo_add_vcan_test(NAME exo_controller_closed_loop_vcan
                  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/closed_loop_vcan.sh
                          $<TARGET_FILE:exo_sim_bin> $<TARGET_FILE:exo_controller_bin>
                          $<TARGET_FILE:exo_candecode> ${PROJECT_SOURCE_DIR}
                  TIMEOUT 420)
