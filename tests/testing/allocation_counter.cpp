// Replaces the global operator new/delete to count allocations, so tests can check that the
// real-time calls allocate nothing. Every replaceable form, the nothrow ones included: a form
// left out would come from the library (or from AddressSanitizer, which replaces them all) and
// its memory would reach our delete, which frees with free(). In a translation unit of its own, and
// noinline: GCC's -Wmismatched-new-delete misfires when it inlines a replaced operator into its
// callers.
#include "allocation_counter.hpp"

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace {
std::atomic<long> g_allocations{0};

void* TryAllocate(std::size_t size, std::size_t align) noexcept {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (size == 0) size = 1;
  return align <= alignof(std::max_align_t)
             ? std::malloc(size)
             : std::aligned_alloc(align, (size + align - 1) / align * align);
}

void* Allocate(std::size_t size, std::size_t align) {
  void* p = TryAllocate(size, align);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
}  // namespace

namespace exo::test {
long AllocationCount() noexcept { return g_allocations.load(std::memory_order_relaxed); }
}  // namespace exo::test

[[gnu::noinline]] void* operator new(std::size_t size) { return Allocate(size, 0); }
[[gnu::noinline]] void* operator new[](std::size_t size) { return Allocate(size, 0); }
[[gnu::noinline]] void* operator new(std::size_t size, std::align_val_t align) {
  return Allocate(size, static_cast<std::size_t>(align));
}
[[gnu::noinline]] void* operator new[](std::size_t size, std::align_val_t align) {
  return Allocate(size, static_cast<std::size_t>(align));
}
[[gnu::noinline]] void* operator new(std::size_t size, const std::nothrow_t& /*tag*/) noexcept {
  return TryAllocate(size, 0);
}
[[gnu::noinline]] void* operator new[](std::size_t size, const std::nothrow_t& /*tag*/) noexcept {
  return TryAllocate(size, 0);
}
[[gnu::noinline]] void* operator new(std::size_t size, std::align_val_t align,
                                     const std::nothrow_t& /*tag*/) noexcept {
  return TryAllocate(size, static_cast<std::size_t>(align));
}
[[gnu::noinline]] void* operator new[](std::size_t size, std::align_val_t align,
                                       const std::nothrow_t& /*tag*/) noexcept {
  return TryAllocate(size, static_cast<std::size_t>(align));
}
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete[](void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t /*size*/) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete[](void* p, std::size_t /*size*/) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::align_val_t /*align*/) noexcept {
  std::free(p);
}
[[gnu::noinline]] void operator delete[](void* p, std::align_val_t /*align*/) noexcept {
  std::free(p);
}
[[gnu::noinline]] void operator delete(void* p, std::size_t /*size*/,
                                       std::align_val_t /*align*/) noexcept {
  std::free(p);
}
[[gnu::noinline]] void operator delete[](void* p, std::size_t /*size*/,
                                         std::align_val_t /*align*/) noexcept {
  std::free(p);
}
[[gnu::noinline]] void operator delete(void* p, const std::nothrow_t& /*tag*/) noexcept {
  std::free(p);
}
[[gnu::noinline]] void operator delete[](void* p, const std::nothrow_t& /*tag*/) noexcept {
  std::free(p);
}
[[gnu::noinline]] void operator delete(void* p, std::align_val_t /*align*/,
                                       const std::nothrow_t& /*tag*/) noexcept {
  std::free(p);
}
[[gnu::noinline]] void operator delete[](void* p, std::align_val_t /*align*/,
                                         const std::nothrow_t& /*tag*/) noexcept {
  std::free(p);
}
