# Support code shared by several test binaries (not a suite of its own). An object library, so
# linking it puts the replaced operator new/delete into the test binary unconditionally.
add_library(exo_test_allocation_counter OBJECT allocation_counter.cpp)
target_include_directories(exo_test_allocation_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
exo_target_warnings(exo_test_allocation_counter)
