// Large arrays backed by transparent huge pages.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

#ifdef __linux__
#include <sys/mman.h>
#endif

namespace kiln {

// Buffers of at least this many bytes are worth huge pages.
constexpr size_t kHugePageMinBytes = size_t(4) << 20;

// Resizes v to n elements. When that allocates a large new buffer, the kernel
// is first asked (madvise) to back it with 2 MB pages: first-touch page faults
// dominate building big arrays on virtual machines, and a huge page takes one
// fault instead of 512. Only advice; where it is refused nothing changes.
template <class T>
void resize_huge(std::vector<T>& v, size_t n) {
#ifdef __linux__
  constexpr size_t kHuge = size_t(2) << 20;
  if (n > v.capacity() && n * sizeof(T) >= kHugePageMinBytes) {
    v.reserve(n);
    const uintptr_t begin = reinterpret_cast<uintptr_t>(v.data());
    const uintptr_t first = (begin + kHuge - 1) & ~uintptr_t(kHuge - 1);
    const uintptr_t last = (begin + n * sizeof(T)) & ~uintptr_t(kHuge - 1);
    if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
  }
#endif
  v.resize(n);
}

// An allocator for index arrays that are written in full right after they
// are sized: resize() leaves new elements uninitialised (std::vector would
// zero them, a second pass over memory that costs as much as the real one),
// and large buffers are 2 MB aligned and advised onto huge pages whole.
template <class T>
struct HugePageAllocator {
  static_assert(std::is_trivially_copyable_v<T>, "for plain index and value arrays");
  using value_type = T;

  HugePageAllocator() = default;
  template <class U>
  HugePageAllocator(const HugePageAllocator<U>&) noexcept {}

  T* allocate(size_t n) {
    if (n > size_t(-1) / sizeof(T)) throw std::bad_array_new_length();
    const size_t bytes = n * sizeof(T);
    if (bytes < kHugePageMinBytes) return static_cast<T*>(::operator new(bytes));
    constexpr size_t kHuge = size_t(2) << 20;
    const size_t rounded = (bytes + kHuge - 1) & ~(kHuge - 1);
    void* p = std::aligned_alloc(kHuge, rounded);
    if (!p) throw std::bad_alloc();
#ifdef __linux__
    madvise(p, rounded, MADV_HUGEPAGE);
#endif
    return static_cast<T*>(p);
  }
  void deallocate(T* p, size_t n) noexcept {
    if (n * sizeof(T) < kHugePageMinBytes)
      ::operator delete(p);
    else
      std::free(p);
  }
  // Default-initialisation: no zeroing of trivial types.
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }

  template <class U>
  bool operator==(const HugePageAllocator<U>&) const noexcept {
    return true;
  }
};

// A vector whose resize() does not initialise and whose big buffers sit on
// huge pages; for derived index arrays that are overwritten in full.
template <class T>
using HugeVector = std::vector<T, HugePageAllocator<T>>;

}  // namespace kiln
