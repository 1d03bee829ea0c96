# exo-bringup: CANopen master bring-up of a bus's CiA 402 drives, then a safe shutdown.
add_executable(exo_bringup main.cpp)
set_target_properties(exo_bringup PROPERTIES OUTPUT_NAME exo-bringup)
target_link_libraries(exo_bringup PRIVATE exo::hil exo::cli)
exo_target_warnings(exo_bringup)
install(TARGETS exo_bringup RUNTIME DESTINATION bin)

if(EXO_BUILD_TESTS)
  # A bad option value is a usage error naming the option (exit status 2), never a value cut to
  # fit (70000 ms would have become 4464 ms as a 16-bit heartbeat time), and it is found before
  # any interface is opened.
  add_test(NAME BringupRefusesAnOutOfRangeOption
           COMMAND exo_bringup --can vcan-none --heartbeat-timeout-ms 70000)
  set_tests_properties(BringupRefusesAnOutOfRangeOption PROPERTIES LABELS "unit"
                       PASS_REGULAR_EXPRESSION
                       "--heartbeat-timeout-ms: '70000' is not an integer in 0\\.\\.65535")
endif()
