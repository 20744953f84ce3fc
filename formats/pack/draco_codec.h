// The Draco codec of GeoBuffer chunks (SPEC.md, "Draco codec"): the vertices
// and indices of a triangle GeoBuffer as one Draco mesh (edgebreaker), the
// header, descriptors and any extra streams kept as they are. The only part of
// the pack reader that needs Draco.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "formats/pack/pack_chunks.h"

namespace kiln {

// Largest vertex and index counts a Draco-coded chunk may have; the reader
// rejects larger counts before decoding, the writer refuses larger meshes.
inline constexpr uint32_t kMaxDracoVertexCount = uint32_t(1) << 26;
inline constexpr uint32_t kMaxDracoIndexCount = 3 * (uint32_t(1) << 26);

// Why a GeoBuffer chunk with this header cannot go through the Draco codec
// (not triangles, shared quad indices, no position, a dynamic buffer, an
// attribute Draco does not carry, a stream that refers to vertices), or ""
// when it can. Only the header fields and descriptors are looked at.
std::string draco_unsupported_reason(const GeoBufferChunk& g);

// One chunk through the Draco codec: `stored` are the Codec::Draco bytes and
// `decoded` the chunk they decode to, which is what a reader gets back (Draco
// reorders vertices and triangles and quantises float attributes, so it is not
// the input chunk). Deterministic. Throws PackError when the chunk is not a
// valid GeoBuffer chunk or Draco cannot take it (draco_unsupported_reason).
struct DracoEncoded {
  std::vector<uint8_t> stored;
  std::vector<uint8_t> decoded;
};
DracoEncoded encode_geobuffer_draco(std::span<const uint8_t> chunk);

// Decodes Codec::Draco bytes to the GeoBuffer chunk, which must be exactly
// `decoded_size` bytes. The header and descriptors are checked (and their
// implied size against `decoded_size`) before Draco runs, the decoded mesh
// against them before the chunk is allocated; throws PackError naming the problem.
std::vector<uint8_t> decode_geobuffer_draco(std::span<const uint8_t> stored, uint64_t decoded_size);

// The Draco library's version ("1.5.5"), which encodings depend on.
std::string draco_library_version();

}  // namespace kiln
