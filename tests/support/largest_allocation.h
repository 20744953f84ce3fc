// Replaces the global operator new of the test binary that includes this
// (once, in one .cpp) so that a test can see the largest single allocation
// since it reset g_largest_allocation: forged sizes must be refused before
// anything of their size is allocated.
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

inline std::atomic<size_t> g_largest_allocation{0};

inline void* note_allocation(size_t n) noexcept {
  size_t seen = g_largest_allocation.load(std::memory_order_relaxed);
  while (n > seen && !g_largest_allocation.compare_exchange_weak(seen, n)) {
  }
  return std::malloc(n ? n : 1);
}

[[gnu::noinline]] void* operator new(size_t n) {
  if (void* p = note_allocation(n)) return p;
  throw std::bad_alloc();
}
// The nothrow form too (std::stable_sort's buffer), so that every pointer
// the deletes below free came from malloc, also under AddressSanitizer.
[[gnu::noinline]] void* operator new(size_t n, const std::nothrow_t&) noexcept {
  return note_allocation(n);
}
// Not inlined, so the compiler never pairs a free with a new it can see.
[[gnu::noinline]] void operator delete(void* p) noexcept {
  std::free(p);
}
[[gnu::noinline]] void operator delete(void* p, size_t) noexcept {
  std::free(p);
}
[[gnu::noinline]] void operator delete(void* p, const std::nothrow_t&) noexcept {
  std::free(p);
}
