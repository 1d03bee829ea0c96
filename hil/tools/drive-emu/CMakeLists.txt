# exo-drive-emu: the CiA 402 drives of a bus map, emulated on a SocketCAN interface.
add_executable(exo_drive_emu main.cpp)
set_target_properties(exo_drive_emu PROPERTIES OUTPUT_NAME exo-drive-emu)
target_link_libraries(exo_drive_emu PRIVATE exo::hil exo::cli)
exo_target_warnings(exo_drive_emu)
install(TARGETS exo_drive_emu RUNTIME DESTINATION bin)

if(EXO_BUILD_TESTS)
  # A fault code that is not 16-bit hex is a usage error naming the option (exit status 2).
  add_test(NAME DriveEmuRefusesABadFaultCode COMMAND exo_drive_emu --can vcan-none --fault 3:23G0@1)
  set_tests_properties(DriveEmuRefusesABadFaultCode PROPERTIES LABELS "unit"
                       PASS_REGULAR_EXPRESSION "--fault: CODE '23G0' is not a hex integer")
endif()
