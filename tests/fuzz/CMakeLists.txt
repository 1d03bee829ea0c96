# libFuzzer targets (docs/fuzzing.md, scripts/fuzz): one <name>_fuzz per parser or decoder that
# takes outside input, each linking only the library its parser lives in. Added by the
# top-level CMakeLists.txt with EXO_FUZZ=ON (clang), which compiles every exohil target with
# -fsanitize=fuzzer-no-link,address,undefined; the targets add libFuzzer's main here.
set(EXO_FUZZ_TARGETS_HIL candump frame_decoder rft sdo_server eds bus_map)
set(EXO_FUZZ_TARGETS_MODEL subjects urdf)
set(EXO_FUZZ_TARGETS_SIM scenarios sim_config fault_spec)
set(EXO_FUZZ_TARGETS_CONTROLLER controller_config law_config)

set(fuzz_all)
foreach(lib hil model sim controller)
  string(TOUPPER ${lib} upper)
  foreach(name IN LISTS EXO_FUZZ_TARGETS_${upper})
    add_executable(${name}_fuzz ${name}_fuzz.cpp)
    target_include_directories(${name}_fuzz PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(${name}_fuzz PRIVATE EXO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    target_link_libraries(${name}_fuzz PRIVATE exo::${lib} exo::hil)
    target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
    exo_target_warnings(${name}_fuzz)
    list(APPEND fuzz_all ${name}_fuzz)
  endforeach()
endforeach()
# `cmake --build build-fuzz --target exo_fuzz` builds every target and nothing else.
add_custom_target(exo_fuzz DEPENDS ${fuzz_all})
