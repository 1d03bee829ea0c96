# Style gates: the layout of every C++ file against .clang-format.
add_test(NAME lint.clang_format COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-format)
set_tests_properties(lint.clang_format PROPERTIES LABELS "lint")

# clang-tidy (the repository's .clang-tidy, clang-tidy 14) over every .cpp of hil/, tests/hil,
# sim/src, sim/tools, controller/src and controller/tools (87 files), with this build's
# compile_commands.json; two files at a time (PROCESSORS tells ctest so).
#  - lint.clang_tidy: the whole gate. About 14 min on an idle two-core machine, 38 min on one
#    shared with two builds: the timeout leaves room for a loaded machine within CI's 90
#    minutes. .ci/run runs it (as a step of its own after scripts/test), and scripts/test --all.
#  - lint.clang_tidy_changed: only the files whose clean result is not recorded and that differ
#    from the upstream fork point (scripts/check-tidy --changed): what the default scripts/test
#    runs, seconds after a small change, nothing on a fresh clone.
add_test(NAME lint.clang_tidy COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-tidy ${CMAKE_BINARY_DIR})
set_tests_properties(lint.clang_tidy PROPERTIES LABELS "lint;tidy_full" PROCESSORS 2 TIMEOUT 3000)
add_test(NAME lint.clang_tidy_changed
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-tidy --changed ${CMAKE_BINARY_DIR})
set_tests_properties(lint.clang_tidy_changed PROPERTIES LABELS "lint" PROCESSORS 2 TIMEOUT 3000)
