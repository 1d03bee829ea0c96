# Style gates: the layout of every C++ file against .clang-format.
add_test(NAME lint.clang_format COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-format)
set_tests_properties(lint.clang_format PROPERTIES LABELS "lint")

# clang-tidy (the repository's .clang-tidy, clang-tidy 14) over every .cpp of hil/, tests/hil,
# sim/src, sim/tools, controller/src and controller/tools (86 files), with this build's
# compile_commands.json; two files at a time (PROCESSORS tells ctest so). About 8.5 min for the 68
# files without controller/ on an idle two-core machine, 38 min for all 86 on one shared with two
# builds: the timeout leaves room for a loaded machine within CI's 90 minutes.
add_test(NAME lint.clang_tidy COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-tidy ${CMAKE_BINARY_DIR})
set_tests_properties(lint.clang_tidy PROPERTIES LABELS "lint" PROCESSORS 2 TIMEOUT 3000)
