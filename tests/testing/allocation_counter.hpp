#pragma once
/// @file
/// Allocation counter shared by the test binaries that prove a real-time path allocates nothing.
/// Linking the object library exo_test_allocation_counter (tests/testing/CMakeLists.txt) replaces
/// the global operator new/delete of that binary with counting ones; a test reads the count
/// before and after the calls under test and expects no difference.

namespace exo::test {
/// Number of operator new / new[] calls (ordinary, aligned, nothrow) since the program started
/// (every thread; relaxed, so read it from the thread that made the calls).
long AllocationCount() noexcept;
}  // namespace exo::test
