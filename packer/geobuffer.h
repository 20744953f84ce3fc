// GeoBuffers: one vertex buffer and one index buffer with their layout,
// primitive type, material slot and bounds, ready for a GPU. Some programs add
// further per-element streams (a dynamic mesh's non-position attributes, a
// shadow volume's face planes and edge records).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

namespace kiln {

// How one attribute value is stored. Values equal the pack format's
// AttributeFormat ids (formats/pack/pack_format.h).
enum class VertexFormat : uint8_t {
  Float32x2 = 1,
  Float32x3 = 2,
  Float32x4 = 3,
  Float32x1 = 4,
  Float16x2 = 5,  // IEEE half floats (Imath::half)
  Float16x4 = 6,
  Unorm16x4 = 7,  // quantised positions: xyz decoded by GeoBuffer::position_decode, w = 0
  Snorm16x2 = 8,  // octahedral unit vector (normals)
  Snorm8x4 = 9,   // xyz unit vector, w = 0 or the tangent's handedness sign
  Unorm8x4 = 10,  // colours
  Uint32x1 = 11,
  Uint32x4 = 12,  // records of four indices (shadow edges: v0, v1, f0, f1)
};

// Bytes of one value of `format`.
uint32_t vertex_format_size(VertexFormat format);

// One attribute of an interleaved element. Semantics kiln writes (the pack
// format gives each an id): position, normal, tangent, uv0, uv1, color0 (all
// programs' vertices); center, corner, size (sprites and trees); other_end,
// side (thicklines); face_normal0, face_normal1, edge_flags (outlines, finns);
// vertex_normal (finns); plane (shadow face planes); edge (shadow edge records).
struct VertexAttribute {
  std::string semantic;
  VertexFormat format = VertexFormat::Float32x3;
  uint32_t offset = 0;  // bytes from the start of the element
};

struct VertexLayout {
  std::vector<VertexAttribute> attributes;
  uint32_t stride = 0;
  // The attribute with this semantic, or nullptr when the layout has none.
  const VertexAttribute* find(std::string_view semantic) const;
};

// An extra array of interleaved elements beside the vertex buffer.
struct GeoStream {
  std::string name;  // "attributes" (dynamic), "planes", "edges" (shadow)
  VertexLayout layout;
  uint32_t count = 0;
  std::vector<uint8_t> bytes;  // count * layout.stride bytes
};

// Values equal the pack format's PrimitiveKind ids.
enum class Primitive : uint8_t { Triangles = 1, Lines = 2, Points = 3 };

// Where a GeoBuffer's indices come from.
enum class IndexSource : uint8_t {
  Own = 0,          // `indices` below
  SharedQuads = 1,  // the pack's one shared quad index buffer (sprites, trees): quad q is
                    // vertices 4q..4q+3, triangles (0, 1, 2) and (0, 2, 3); index_count = 6 * quads
};

// Quantised positions decode as offset + scale * (unorm16 / 65535), per axis.
struct PositionDecode {
  glm::vec3 offset{0.0f};
  glm::vec3 scale{1.0f};
};

struct GeoBuffer {
  std::string program;    // "static", "dynamic", "sprites", ...
  uint32_t material = 0;  // material slot of the export
  Primitive primitive = Primitive::Triangles;
  bool dynamic = false;  // meant to be rewritten every frame (positions in the vertex buffer only)
  VertexLayout layout;
  uint32_t vertex_count = 0;
  std::vector<uint8_t> vertices;   // vertex_count * layout.stride bytes, interleaved
  PositionDecode position_decode;  // used when the position attribute is Unorm16x4
  IndexSource index_source = IndexSource::Own;
  uint32_t index_size = 2;  // 2 or 4 bytes
  uint32_t index_count = 0;
  std::vector<uint8_t> indices;    // index_count * index_size bytes, little-endian (Own only)
  std::vector<GeoStream> streams;  // extra arrays, in the program's order
  glm::vec3 bounds_min{0.0f};
  glm::vec3 bounds_max{0.0f};
};

}  // namespace kiln
