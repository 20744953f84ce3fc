// The `.kpack` container, version 1: constants shared by writer and reader.
// The byte layout is specified in formats/pack/SPEC.md.
#pragma once

#include <cstdint>

namespace kiln {

inline constexpr char kPackMagic[8] = {'K', 'I', 'L', 'N', 'P', 'A', 'C', 'K'};
inline constexpr uint32_t kPackVersion = 1;
inline constexpr uint32_t kPackAlignment = 64;  // payload alignment for zero-copy mapping
inline constexpr uint32_t kMaxChunkName = 64;

enum class ChunkKind : uint32_t {
  Meta = 1,       // UTF-8 JSON: pack name, exports, materials, chunk roles
  GeoBuffer = 2,  // one GeoBuffer: binary header, vertex bytes, index bytes
  Texture = 3,    // one texture: binary header, pixel bytes
};

enum class Codec : uint32_t {
  None = 0,  // stored as is
  Zstd = 1,  // zstd frame
};

}  // namespace kiln
