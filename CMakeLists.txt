cmake_minimum_required(VERSION 3.25)
project(exohil VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(EXO_BUILD_TESTS "Build the GoogleTest suites and register them with CTest" ON)
option(EXO_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(EXO_WERROR "Treat compiler warnings as errors (CI turns this on)" OFF)
option(EXO_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only; docs/fuzzing.md)" OFF)
# The warning gate is the gcc build's: clang's warnings differ (e.g. -Wshorten-64-to-32 on
# Bullet's int-indexed arrays), so CI's -Werror is not forced on the clang fuzz build.
if(DEFINED ENV{CI} AND NOT EXO_FUZZ)
  set(EXO_WERROR ON CACHE BOOL "" FORCE)
endif()

# Sanitizers (docs/sanitizers.md): a comma list for -fsanitize= (address,undefined or thread),
# applied to every target of the project, compile and link; empty by default. Findings stop the
# program (-fno-sanitize-recover=all), so a test that trips one fails. scripts/test --sanitize
# builds such a tree in a folder of its own. Third-party libraries stay uninstrumented.
set(EXO_SANITIZE "" CACHE STRING "Sanitizers for -fsanitize= (e.g. address,undefined or thread)")
if(EXO_SANITIZE)
  string(REPLACE "," ";" _exo_sanitizers "${EXO_SANITIZE}")
  if("thread" IN_LIST _exo_sanitizers AND
     ("address" IN_LIST _exo_sanitizers OR "leak" IN_LIST _exo_sanitizers))
    message(FATAL_ERROR "EXO_SANITIZE=${EXO_SANITIZE}: thread cannot be combined with address "
                        "or leak (gcc refuses it); build them in separate trees")
  endif()
  set(EXO_SANITIZE_FLAGS -fsanitize=${EXO_SANITIZE})
  add_compile_options(${EXO_SANITIZE_FLAGS} -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(${EXO_SANITIZE_FLAGS})
endif()

# Fuzzing (scripts/fuzz, build-fuzz/): every exohil target is compiled with the fuzzer's coverage
# instrumentation and AddressSanitizer + UndefinedBehaviorSanitizer, so that the coverage the
# fuzzer steers by reaches into the parsers and any memory error or UB aborts; the targets in
# tests/fuzz add libFuzzer's main at link (-fsanitize=fuzzer).
if(EXO_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "EXO_FUZZ needs clang (libFuzzer), not ${CMAKE_CXX_COMPILER_ID}: "
                        "configure with CXX=clang++ (scripts/fuzz does)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings for every exohil target; applied PRIVATE through exo_target_warnings().
function(exo_target_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wno-sign-conversion -Wnon-virtual-dtor -Wold-style-cast
                                           -Woverloaded-virtual)
  if(EXO_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(EXO_SANITIZE)
    # The instrumentation makes gcc's flow analysis report uninitialised reads that cannot
    # happen (libstdc++'s <regex> std::function moves, inlined into our code); gcc's manual warns
    # against -Werror with sanitizers for this warning above all. The regular build keeps it.
    target_compile_options(${target} PRIVATE -Wno-maybe-uninitialized)
  endif()
  if(EXO_SANITIZE MATCHES "thread")
    # -Wtsan: ThreadSanitizer does not model atomic_thread_fence, which Boost.Asio's scheduler
    # uses (executor_op, inlined into SocketCanChannel). Asio is used from one thread only here,
    # so the fence orders nothing TSan must see; the warning is about the library, not our code.
    target_compile_options(${target} PRIVATE -Wno-tsan)
  endif()
endfunction()

find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)

if(EXO_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
endif()
if(EXO_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# One library per folder; dependency direction sim -> model + hil, controller -> model + hil,
# never controller <-> sim, model -> support only, support -> nothing of ours
# (docs/architecture.md). cli/ (exo::cli, the tools' option parsing on CLI11) uses nothing of
# ours and only the tools link it.
add_subdirectory(support)
add_subdirectory(cli)
add_subdirectory(hil)
foreach(part model controller sim validate)
  if(EXISTS ${PROJECT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()
# viewer/: exo-view, the browser replay of a run (npm + esbuild, no C++; docs/viewer.md).
add_subdirectory(viewer)

# Install rules and the exported package (find_package(exohil); tests/package builds a consumer
# against an installed tree): libraries, headers, the tools in bin/, config/ and urdf/ in
# share/exohil/.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(EXOHIL_INSTALL_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/exohil)
set(EXOHIL_INSTALL_CONFIG_DIR ${CMAKE_INSTALL_DATADIR}/exohil/config)
set(EXOHIL_INSTALL_URDF_DIR ${CMAKE_INSTALL_DATADIR}/exohil/urdf)
foreach(lib support hil model controller sim validate)
  set_target_properties(exo_${lib} PROPERTIES EXPORT_NAME ${lib})
  if(EXO_SANITIZE)
    # Instrumented archives need the sanitizer runtime: a consumer of the package links it too.
    target_link_options(exo_${lib} INTERFACE ${EXO_SANITIZE_FLAGS})
  endif()
  install(TARGETS exo_${lib} EXPORT exohilTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(DIRECTORY ${lib}/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endforeach()
install(TARGETS exo_sim_bin exo_controller_bin exo_validate_bin exo_candecode exo_candiff exo_drive_emu exo_bringup
                exo-make-arm exo-kinematics exo-fit-exoskeleton
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY config/ DESTINATION ${EXOHIL_INSTALL_CONFIG_DIR})
install(DIRECTORY urdf/ DESTINATION ${EXOHIL_INSTALL_URDF_DIR})
install(PROGRAMS scripts/plot_validation.py DESTINATION ${CMAKE_INSTALL_DATADIR}/exohil/scripts)
install(EXPORT exohilTargets NAMESPACE exohil:: DESTINATION ${EXOHIL_INSTALL_CMAKE_DIR})
configure_package_config_file(cmake/exohilConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/exohilConfig.cmake INSTALL_DESTINATION ${EXOHIL_INSTALL_CMAKE_DIR}
  PATH_VARS EXOHIL_INSTALL_CONFIG_DIR EXOHIL_INSTALL_URDF_DIR)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/exohilConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/exohilConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/exohilConfigVersion.cmake
        DESTINATION ${EXOHIL_INSTALL_CMAKE_DIR})

if(EXO_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(EXO_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
