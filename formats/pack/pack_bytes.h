// Little-endian loads and stores shared by the pack writer, reader and chunk
// codecs. Byte by byte, so they work at any alignment on any host.
#pragma once

#include <bit>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace kiln::pack_bytes {

inline uint32_t load_u32(const uint8_t* p) {
  return uint32_t(p[0]) | uint32_t(p[1]) << 8 | uint32_t(p[2]) << 16 | uint32_t(p[3]) << 24;
}

inline uint64_t load_u64(const uint8_t* p) {
  return uint64_t(load_u32(p)) | uint64_t(load_u32(p + 4)) << 32;
}

inline float load_f32(const uint8_t* p) {
  return std::bit_cast<float>(load_u32(p));
}

inline void store_u32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = uint8_t(v >> (8 * i));
}

inline void store_u64(uint8_t* p, uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = uint8_t(v >> (8 * i));
}

inline void store_f32(uint8_t* p, float v) {
  store_u32(p, std::bit_cast<uint32_t>(v));
}

// Rounds `n` up to a multiple of `alignment` (a power of two).
inline uint64_t align_up(uint64_t n, uint64_t alignment) {
  return (n + alignment - 1) & ~(alignment - 1);
}

}  // namespace kiln::pack_bytes
