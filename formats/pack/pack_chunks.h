// Binary layouts of the GeoBuffer and Texture chunks (SPEC.md). Plain structs
// over the C++ standard library only, so that a runtime embedding the pack
// reader can parse chunks without kiln's math library; packer/pack_records.h
// converts between these and kiln's GeoBuffer.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "formats/pack/pack_format.h"

namespace kiln {

// Longest program name a GeoBuffer chunk holds (its field is 32 bytes, NUL-padded).
inline constexpr uint32_t kMaxProgramName = 31;
// Limits a parser enforces so that sizes computed from them cannot overflow.
inline constexpr uint32_t kMaxGeoAttributes = 16;
inline constexpr uint32_t kMaxGeoStride = 256;
inline constexpr uint32_t kMaxTextureChunkSide = 65536;

struct GeoAttributeDesc {
  AttributeSemantic semantic = AttributeSemantic::Position;
  AttributeFormat format = AttributeFormat::Float32x3;
  uint32_t offset = 0;  // bytes from the start of the vertex
};

// A GeoBuffer chunk's content. The spans do not own: from
// parse_geobuffer_chunk they point into the parsed bytes (zero-copy when those
// come from PackReader::view); for encode_geobuffer_chunk, into the caller's data.
struct GeoBufferChunk {
  std::string program;  // 1 to kMaxProgramName bytes, e.g. "static"
  uint32_t material = 0;
  PrimitiveKind primitive = PrimitiveKind::Triangles;
  std::vector<GeoAttributeDesc> attributes;
  uint32_t stride = 0;
  uint32_t vertex_count = 0;
  uint32_t index_size = 2;  // 2 or 4
  uint32_t index_count = 0;
  float bounds_min[3] = {0.0f, 0.0f, 0.0f};
  float bounds_max[3] = {0.0f, 0.0f, 0.0f};
  std::span<const uint8_t> vertices;  // vertex_count * stride bytes
  std::span<const uint8_t> indices;   // index_count * index_size bytes, little-endian
};

// Serialises a GeoBuffer chunk. Throws PackError when the content is invalid
// (the same checks parse_geobuffer_chunk makes), so a writer cannot produce a
// chunk the reader rejects.
std::vector<uint8_t> encode_geobuffer_chunk(const GeoBufferChunk& geo);

// Parses and validates a GeoBuffer chunk: every size against the span, the
// layout (known ids, attributes inside the stride, no duplicate semantics),
// the index count against the primitive, and every index < vertex_count, so a
// GPU never fetches outside the vertex buffer. Throws PackError.
GeoBufferChunk parse_geobuffer_chunk(std::span<const uint8_t> bytes);

// A Texture chunk's content; level spans as in GeoBufferChunk. Level k is
// max(1, width >> k) x max(1, height >> k) pixels, rows top to bottom, tightly packed.
struct TextureChunk {
  uint32_t width = 0;
  uint32_t height = 0;
  PixelFormat format = PixelFormat::RGBA8_SRGB;
  std::vector<std::span<const uint8_t>> levels;
};

// Serialises a Texture chunk. Throws PackError when sizes are inconsistent.
std::vector<uint8_t> encode_texture_chunk(const TextureChunk& tex);

// Parses and validates a Texture chunk. Throws PackError.
TextureChunk parse_texture_chunk(std::span<const uint8_t> bytes);

// Names of semantics as kiln spells them ("position", "normal", "tangent",
// "uv0", "uv1", "color0"); nullptr / nullopt for unknown values.
const char* semantic_name(AttributeSemantic semantic);
std::optional<AttributeSemantic> semantic_from_name(std::string_view name);

// Bytes of one attribute value (0 for an unknown format).
uint32_t attribute_format_size(AttributeFormat format);

// Bytes per pixel of an uncompressed format (0 for block-compressed or unknown).
uint32_t pixel_format_size(PixelFormat format);

// Bytes of one w x h level: w * h * pixel size uncompressed, ceil(w/4) *
// ceil(h/4) blocks of 8 (BC1, BC4) or 16 (BC3, BC5) bytes; 0 for an unknown format.
uint64_t level_size(PixelFormat format, uint32_t w, uint32_t h);

}  // namespace kiln
