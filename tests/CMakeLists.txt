# Every folder below tests/ with a CMakeLists.txt is a suite: hil/ (unit tests of exo::hil),
# vcan/ (tests on real SocketCAN through scripts/vcan-run, label `vcan`), dbc/ (independent DBC
# checks with canmatrix), and so on.
include(GoogleTest)

# Path of the vcan runner; tests labelled `vcan` are run through it.
set(EXO_VCAN_RUN ${PROJECT_SOURCE_DIR}/scripts/vcan-run CACHE INTERNAL "")
# Debian's interpreter, which sees python3-canmatrix and friends (see docs/architecture.md).
set(EXO_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with Debian's python3-* packages")

# exo_label_threaded_tests(<target> <regex>): the tests of <target> (found by
# gtest_discover_tests, called first) whose names match <regex> get the labels `unit` and
# `threads`: they run code on more than one thread, and scripts/test --sanitize thread runs them
# under ThreadSanitizer (docs/sanitizers.md). A hook in ctest's own files, after the discovered
# list: gtest_discover_tests' PROPERTIES flattens a list value such as "unit;threads".
function(exo_label_threaded_tests target regex)
  set(hook ${CMAKE_CURRENT_BINARY_DIR}/${target}_threads_label.cmake)
  file(WRITE ${hook} "foreach(t IN LISTS ${target}_TESTS)\n"
                     "  if(t MATCHES [==[${regex}]==])\n"
                     "    set_tests_properties(\"\${t}\" PROPERTIES LABELS \"unit;threads\")\n"
                     "  endif()\n"
                     "endforeach()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${hook})
endfunction()

# tests/fuzz is not a suite: the top-level CMakeLists.txt adds it with EXO_FUZZ (clang only).
# Shared test support first (the allocation counter), then every suite.
add_subdirectory(testing)
file(GLOB EXO_TEST_SUITES LIST_DIRECTORIES true CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT EXO_TEST_SUITES)
foreach(dir IN LISTS EXO_TEST_SUITES)
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt AND NOT dir MATCHES "/(testing|fuzz)$")
    add_subdirectory(${dir})
  endif()
endforeach()
