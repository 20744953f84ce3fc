// The meshopt codecs of GeoBuffer chunks (SPEC.md, "Meshopt codecs"): each
// section through meshoptimizer's vertex or index codec, the header and
// descriptors kept as they are. Needs only the C++ standard library, zstd and
// meshoptimizer.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace kiln {

// The Codec::MeshoptVertexIndex bytes of a GeoBuffer chunk. Decoding them
// gives back exactly `chunk`: a triangle index section the index buffer codec
// would not reproduce exactly (it may rotate triangles) goes through the index
// sequence codec instead. Throws PackError when `chunk` is not a valid GeoBuffer chunk.
std::vector<uint8_t> encode_geobuffer_meshopt(std::span<const uint8_t> chunk);

// Decodes Codec::MeshoptVertexIndex bytes to the GeoBuffer chunk, which must
// be exactly `decoded_size` bytes. Every size is checked before decoding and
// every meshopt return code after; throws PackError naming the problem.
std::vector<uint8_t> decode_geobuffer_meshopt(std::span<const uint8_t> stored,
                                              uint64_t decoded_size);

}  // namespace kiln
