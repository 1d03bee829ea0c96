# Style gates: the layout of every C++ file against .clang-format.
add_test(NAME lint.clang_format COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-format)
set_tests_properties(lint.clang_format PROPERTIES LABELS "lint")

# clang-tidy (the repository's .clang-tidy, clang-tidy 14) over every .cpp of hil/, tests/hil,
# sim/src, sim/tools, controller/src and controller/tools (87 files), with this build's
# compile_commands.json; two files at a time (PROCESSORS tells ctest so).
#  - lint.clang_tidy: the whole gate. 5.4 to 6 min on an idle two-core machine, 38 min on one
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

# The direction of the dependency arrows between support/, model/, hil/, sim/ and controller/, from the
# #include lines; and, so that the check is known to bite, the same script on a scratch tree
# whose sim/ includes the controller and whose model/ includes Bullet must fail.
add_test(NAME lint.include_direction
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/lint/include_direction.sh ${PROJECT_SOURCE_DIR})
add_test(NAME lint.include_direction_catches_a_wrong_arrow
         COMMAND bash ${PROJECT_SOURCE_DIR}/tests/lint/include_direction.sh --self-test)
set_tests_properties(lint.include_direction lint.include_direction_catches_a_wrong_arrow
                     PROPERTIES LABELS "lint")
