// GeoBuffers: one vertex buffer and one index buffer with their layout,
// primitive type, material slot and bounds, ready for a GPU.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

namespace kiln {

// Values equal the pack format's AttributeFormat ids (formats/pack/pack_format.h).
enum class VertexFormat : uint8_t { Float32x2 = 1, Float32x3 = 2, Float32x4 = 3 };

// One attribute of an interleaved vertex.
struct VertexAttribute {
  std::string semantic;  // "position", "normal", "uv0"
  VertexFormat format = VertexFormat::Float32x3;
  uint32_t offset = 0;  // bytes from the start of the vertex
};

struct VertexLayout {
  std::vector<VertexAttribute> attributes;
  uint32_t stride = 0;
  // The attribute with this semantic, or nullptr when the layout has none.
  const VertexAttribute* find(std::string_view semantic) const;
};

// Values equal the pack format's PrimitiveKind ids.
enum class Primitive : uint8_t { Triangles = 1, Lines = 2, Points = 3 };

struct GeoBuffer {
  std::string program;    // "static"
  uint32_t material = 0;  // material slot of the export
  Primitive primitive = Primitive::Triangles;
  VertexLayout layout;
  uint32_t vertex_count = 0;
  std::vector<uint8_t> vertices;  // vertex_count * layout.stride bytes, interleaved
  uint32_t index_size = 2;        // 2 or 4 bytes
  uint32_t index_count = 0;
  std::vector<uint8_t> indices;  // index_count * index_size bytes, little-endian
  glm::vec3 bounds_min{0.0f};
  glm::vec3 bounds_max{0.0f};
};

}  // namespace kiln
