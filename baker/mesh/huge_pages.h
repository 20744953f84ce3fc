// Large arrays backed by transparent huge pages.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#ifdef __linux__
#include <sys/mman.h>
#endif

namespace kiln {

// Resizes v to n elements. When that allocates a large new buffer, the kernel
// is first asked (madvise) to back it with 2 MB pages: first-touch page faults
// dominate building big arrays on virtual machines, and a huge page takes one
// fault instead of 512. Only advice; where it is refused nothing changes.
template <class T>
void resize_huge(std::vector<T>& v, size_t n) {
#ifdef __linux__
  constexpr size_t kHuge = size_t(2) << 20;
  if (n > v.capacity() && n * sizeof(T) >= 2 * kHuge) {
    v.reserve(n);
    const uintptr_t begin = reinterpret_cast<uintptr_t>(v.data());
    const uintptr_t first = (begin + kHuge - 1) & ~uintptr_t(kHuge - 1);
    const uintptr_t last = (begin + n * sizeof(T)) & ~uintptr_t(kHuge - 1);
    if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
  }
#endif
  v.resize(n);
}

}  // namespace kiln
