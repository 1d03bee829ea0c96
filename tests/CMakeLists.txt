# Every folder below tests/ with a CMakeLists.txt is a suite: hil/ (unit tests of exo::hil),
# vcan/ (tests on real SocketCAN through scripts/vcan-run, label `vcan`), dbc/ (independent DBC
# checks with canmatrix), and so on.
include(GoogleTest)

# Path of the vcan runner; tests labelled `vcan` are run through it.
set(EXO_VCAN_RUN ${PROJECT_SOURCE_DIR}/scripts/vcan-run CACHE INTERNAL "")
# Debian's interpreter, which sees python3-canmatrix and friends (see docs/architecture.md).
set(EXO_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with Debian's python3-* packages")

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
