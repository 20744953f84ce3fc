// Editing pack bytes in tests, as a hostile or buggy writer would: reading
// and writing little-endian fields and resealing checksums after an edit, so
// that the reader's structural and codec checks are what a test exercises.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <xxhash.h>

#include "formats/pack/pack_format.h"

namespace kiln::test {

using Bytes = std::vector<uint8_t>;

inline uint32_t u32_at(const Bytes& b, size_t at) {
  return uint32_t(b[at]) | uint32_t(b[at + 1]) << 8 | uint32_t(b[at + 2]) << 16 |
         uint32_t(b[at + 3]) << 24;
}
inline uint64_t u64_at(const Bytes& b, size_t at) {
  uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = v << 8 | b[at + i];
  return v;
}
inline void put_u32(Bytes& b, size_t at, uint32_t v) {
  for (int i = 0; i < 4; ++i) b[at + i] = uint8_t(v >> (8 * i));
}
inline void put_u64(Bytes& b, size_t at, uint64_t v) {
  for (int i = 0; i < 8; ++i) b[at + i] = uint8_t(v >> (8 * i));
}

// Offset of TOC entry i (the writer puts the TOC right after the header).
inline size_t entry(size_t i) {
  return kPackHeaderSize + i * kPackTocEntrySize;
}

// Recomputes the TOC and header checksums (formats/pack/SPEC.md) after an
// edit; a TOC that no longer fits the file is left alone.
inline void reseal(Bytes& b) {
  const uint32_t count = u32_at(b, 16);
  const uint64_t toc = u64_at(b, 24);
  const uint64_t toc_size = uint64_t(count) * kPackTocEntrySize;
  if (toc <= b.size() && toc_size <= b.size() - toc)
    put_u64(b, 40, XXH3_64bits(b.data() + toc, size_t(toc_size)));
  put_u64(b, 56, XXH3_64bits(b.data(), 56));
}

// The same, after first recomputing every chunk's checksum (chunks inside the file).
inline void reseal_all(Bytes& b) {
  const uint32_t count = u32_at(b, 16);
  for (uint32_t i = 0; i < count; ++i) {
    const uint64_t off = u64_at(b, entry(i) + 72), size = u64_at(b, entry(i) + 80);
    if (off <= b.size() && size <= b.size() - off)
      put_u64(b, entry(i) + 96, XXH3_64bits(b.data() + off, size));
  }
  reseal(b);
}

// What f throws as a PackError, or "(no PackError)" when it does not.
inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const PackError& e) {
    return e.what();
  }
  return "(no PackError)";
}

}  // namespace kiln::test
