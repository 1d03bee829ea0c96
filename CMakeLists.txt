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
if(DEFINED ENV{CI})
  set(EXO_WERROR ON CACHE BOOL "" FORCE)
endif()

# Warnings for every exohil target; applied PRIVATE through exo_target_warnings().
function(exo_target_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                           -Wno-sign-conversion -Wnon-virtual-dtor -Wold-style-cast
                                           -Woverloaded-virtual)
  if(EXO_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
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
# never controller <-> sim, model -> nothing of ours (docs/architecture.md).
add_subdirectory(hil)
foreach(part model controller sim)
  if(EXISTS ${PROJECT_SOURCE_DIR}/${part}/CMakeLists.txt)
    add_subdirectory(${part})
  endif()
endforeach()

if(EXO_BUILD_TESTS)
  add_subdirectory(tests)
endif()
