// Vertex layouts of the static and dynamic programs and the quantised
// encodings they store (packer/programs.h, ProgramOptions).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

#include "baker/mesh/mesh.h"
#include "packer/geobuffer.h"
#include "packer/programs.h"

namespace kiln {

// The layout of `attributes` (a subset of "position", "normal", "tangent",
// "uv0", "uv1", "color0", in the given order) with the storage `options`
// chooses, each attribute at a 4-byte aligned offset. Throws
// std::runtime_error for an unknown or repeated attribute.
VertexLayout make_vertex_layout(const std::vector<std::string>& attributes,
                                const ProgramOptions& options);

// The source values of one mesh corner. Missing attributes: the flat normal,
// tangent (0, 0, 0, 1), zero UVs, opaque white.
struct CornerValues {
  glm::vec3 position{0.0f};
  glm::vec3 normal{0.0f, 0.0f, 1.0f};
  glm::vec4 tangent{0.0f, 0.0f, 0.0f, 1.0f};
  glm::vec2 uv0{0.0f};
  glm::vec2 uv1{0.0f};
  glm::vec4 color0{1.0f};
};
CornerValues corner_values(const Mesh& mesh, uint32_t corner, const glm::vec3& flat_normal);

// Quantised positions decode as offset + scale * q / 65535: offset = min,
// scale = max - min (1 where that is 0).
PositionDecode position_decode_for(const glm::vec3& min, const glm::vec3& max);

// Writes one element of `layout` (stride bytes, zero padding) from `v`.
void write_vertex(const VertexLayout& layout, const CornerValues& v, const PositionDecode& decode,
                  uint8_t* out);

// Reads attribute `semantic` of one element back as floats (xyzw, unused
// components 0); positions decoded through `decode`, octahedral normals
// unpacked. Used by bounds and tests.
glm::vec4 read_attribute(const VertexLayout& layout, const uint8_t* element,
                         const std::string& semantic, const PositionDecode& decode);

// The same for an attribute already found in the layout (no name lookup per
// element, for reading whole buffers).
glm::vec4 read_attribute(const VertexAttribute& attribute, const uint8_t* element,
                         const PositionDecode& decode);

// The encodings, exposed for tests.
void encode_oct16(const glm::vec3& n, int16_t out[2]);
glm::vec3 decode_oct16(const int16_t in[2]);
int8_t encode_snorm8(float v);
int16_t encode_snorm16(float v);
uint16_t encode_unorm16(float v);  // v in [0, 1]
uint8_t encode_unorm8(float v);    // v in [0, 1]
uint16_t encode_half(float v);
float decode_half(uint16_t bits);

}  // namespace kiln
