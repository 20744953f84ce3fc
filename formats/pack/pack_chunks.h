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
inline constexpr uint32_t kMaxGeoStreams = 8;
inline constexpr uint32_t kMaxStreamName = 31;
inline constexpr uint32_t kMaxTextureChunkSide = 65536;

struct GeoAttributeDesc {
  AttributeSemantic semantic = AttributeSemantic::Position;
  AttributeFormat format = AttributeFormat::Float32x3;
  uint32_t offset = 0;  // bytes from the start of the vertex
};

// An extra array of interleaved elements beside the vertex buffer.
struct GeoStreamDesc {
  std::string name;  // 1 to kMaxStreamName bytes, unique within the chunk
  std::vector<GeoAttributeDesc> attributes;
  uint32_t stride = 0;
  uint32_t count = 0;
  std::span<const uint8_t> bytes;  // count * stride bytes
};

// A GeoBuffer chunk's content. The spans do not own: from
// parse_geobuffer_chunk they point into the parsed bytes (zero-copy when those
// come from PackReader::view); for encode_geobuffer_chunk, into the caller's data.
struct GeoBufferChunk {
  std::string program;  // 1 to kMaxProgramName bytes, e.g. "static"
  uint32_t material = 0;
  PrimitiveKind primitive = PrimitiveKind::Triangles;
  uint32_t flags = 0;  // kGeoFlagDynamic
  std::vector<GeoAttributeDesc> attributes;
  uint32_t stride = 0;
  uint32_t vertex_count = 0;
  IndexSourceKind index_source = IndexSourceKind::Own;
  uint32_t index_size = 2;  // 2 or 4
  uint32_t index_count = 0;
  float bounds_min[3] = {0.0f, 0.0f, 0.0f};
  float bounds_max[3] = {0.0f, 0.0f, 0.0f};
  // Unorm16x4 positions decode as offset + scale * (q / 65535), per axis.
  float position_offset[3] = {0.0f, 0.0f, 0.0f};
  float position_scale[3] = {1.0f, 1.0f, 1.0f};
  std::span<const uint8_t> vertices;  // vertex_count * stride bytes
  std::span<const uint8_t> indices;   // index_count * index_size bytes, little-endian; empty
                                      // for SharedQuads
  std::vector<GeoStreamDesc> streams;
};

// One section of a GeoBuffer chunk: where it starts and how many bytes it has.
struct GeoSection {
  uint64_t begin = 0;
  uint64_t size = 0;
};

// The header and descriptors of a GeoBuffer chunk with the sections they
// imply: vertices, indices, then each stream.
struct GeoChunkLayout {
  GeoBufferChunk chunk;              // spans empty
  uint64_t descriptor_end = 0;       // bytes of header and descriptors
  std::vector<GeoSection> sections;  // 2 + stream count
  uint64_t total = 0;                // exact chunk size
};

// Serialises a GeoBuffer chunk. Throws PackError when the content is invalid
// (the same checks parse_geobuffer_chunk makes), so a writer cannot produce a
// chunk the reader rejects.
std::vector<uint8_t> encode_geobuffer_chunk(const GeoBufferChunk& geo);

// Parses and validates the header and descriptors at the start of `bytes`
// (which may hold only them): known ids, attributes inside the stride and
// aligned to their component size, no duplicate semantics within a layout,
// index count against the primitive and the index source. Throws PackError.
GeoChunkLayout parse_geobuffer_layout(std::span<const uint8_t> bytes);

// Parses and validates a GeoBuffer chunk: parse_geobuffer_layout, every size
// against the span, zero gaps, and every index < vertex_count, so a GPU never
// fetches outside the vertex buffer. Throws PackError.
GeoBufferChunk parse_geobuffer_chunk(std::span<const uint8_t> bytes);

// The shared quad index chunk (ChunkKind::QuadIndices): quad q is vertices
// 4q..4q+3, triangles (4q, 4q+1, 4q+2) and (4q, 4q+2, 4q+3).
struct QuadIndexChunk {
  uint32_t index_size = 2;  // 2 or 4
  uint32_t quad_count = 0;
  std::span<const uint8_t> indices;  // 6 * quad_count * index_size bytes
};

// The bytes of a quad index chunk for `quad_count` quads. Throws PackError when
// the indices do not fit `index_size`.
std::vector<uint8_t> encode_quad_index_chunk(uint32_t quad_count, uint32_t index_size);

// Parses a quad index chunk, checking every index against the pattern. Throws PackError.
QuadIndexChunk parse_quad_index_chunk(std::span<const uint8_t> bytes);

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
// "uv0", "uv1", "color0", "center", "corner", "size", "other_end", "side",
// "face_normal0", "face_normal1", "edge_flags", "vertex_normal", "plane",
// "edge"); nullptr / nullopt for unknown values.
const char* semantic_name(AttributeSemantic semantic);
std::optional<AttributeSemantic> semantic_from_name(std::string_view name);

// Names of codecs and attribute formats as kiln inspect prints them ("zstd",
// "meshopt_zstd", "float32x3", "unorm16x4", ...); "?" for unknown values.
const char* codec_name(Codec codec);
const char* attribute_format_name(AttributeFormat format);

// Bytes of one attribute value (0 for an unknown format).
uint32_t attribute_format_size(AttributeFormat format);
// Bytes of one component of an attribute value, its alignment (0 for an unknown format).
uint32_t attribute_component_size(AttributeFormat format);

// Bytes per pixel of an uncompressed format (0 for block-compressed or unknown).
uint32_t pixel_format_size(PixelFormat format);

// Bytes of one w x h level: w * h * pixel size uncompressed, ceil(w/4) *
// ceil(h/4) blocks of 8 (BC1, BC4) or 16 (BC3, BC5) bytes; 0 for an unknown format.
uint64_t level_size(PixelFormat format, uint32_t w, uint32_t h);

}  // namespace kiln
