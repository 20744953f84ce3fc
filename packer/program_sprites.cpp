#include "packer/program_sprites.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <map>
#include <stdexcept>
#include <string>

#include "baker/mesh/face_geometry.h"
#include "baker/mesh/mesh_ids.h"
#include "baker/mesh/normals.h"

namespace kiln {

// Vertex bytes are little-endian in a GeoBuffer; they are written here by
// copying host values.
static_assert(std::endian::native == std::endian::little);

namespace {

// Where one quad goes and what it carries.
struct QuadSource {
  glm::vec3 center;
  glm::vec3 normal;
  glm::vec4 color;
};

struct SpriteVertex {
  float center[3];
  float corner[2];
  float size;
  float uv0[2];
  float normal[3];
  float color0[4];  // written only when the mesh has colours
};
constexpr uint32_t kStrideNoColor = 44;
constexpr uint32_t kStrideColor = 60;
static_assert(sizeof(SpriteVertex) == kStrideColor);

constexpr float kSpriteCorners[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
constexpr float kTreeCorners[4][2] = {{-1, 0}, {1, 0}, {1, 1}, {-1, 1}};
constexpr float kUvs[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};

VertexLayout quad_layout(bool color) {
  VertexLayout layout;
  layout.attributes = {{"center", VertexFormat::Float32x3, 0},
                       {"corner", VertexFormat::Float32x2, 12},
                       {"size", VertexFormat::Float32x1, 20},
                       {"uv0", VertexFormat::Float32x2, 24},
                       {"normal", VertexFormat::Float32x3, 32}};
  layout.stride = kStrideNoColor;
  if (color) {
    layout.attributes.push_back({"color0", VertexFormat::Float32x4, 44});
    layout.stride = kStrideColor;
  }
  return layout;
}

GeoBuffer build_slot(const char* program, bool trees, uint32_t slot, float size, bool color,
                     const std::vector<QuadSource>& quads) {
  if (quads.size() > UINT32_MAX / 6)
    throw std::runtime_error(std::string(program) + ": material slot " + std::to_string(slot) +
                             " has " + std::to_string(quads.size()) +
                             " quads, too many for one GeoBuffer");
  GeoBuffer geo;
  geo.program = program;
  geo.material = slot;
  geo.primitive = Primitive::Triangles;
  geo.layout = quad_layout(color);
  const uint32_t stride = geo.layout.stride;
  geo.vertex_count = uint32_t(4 * quads.size());
  geo.vertices.resize(size_t(geo.vertex_count) * stride);
  const auto& corners = trees ? kTreeCorners : kSpriteCorners;
  uint8_t* at = geo.vertices.data();
  for (const QuadSource& q : quads)
    for (int i = 0; i < 4; ++i) {
      const SpriteVertex v = {{q.center.x, q.center.y, q.center.z},
                              {corners[i][0], corners[i][1]},
                              size,
                              {kUvs[i][0], kUvs[i][1]},
                              {q.normal.x, q.normal.y, q.normal.z},
                              {q.color.r, q.color.g, q.color.b, q.color.a}};
      std::memcpy(at, &v, stride);
      at += stride;
    }
  // Every orientation of a quad: a sprite turns freely about its centre (half
  // diagonal size / sqrt 2), a tree about +Y above its base (half width size / 2).
  const float s = std::fabs(size);
  const glm::vec3 below = trees ? glm::vec3(s / 2, 0, s / 2) : glm::vec3(s * float(M_SQRT1_2));
  const glm::vec3 above = trees ? glm::vec3(s / 2, s, s / 2) : below;
  geo.bounds_min = quads.front().center - below;
  geo.bounds_max = quads.front().center + above;
  for (const QuadSource& q : quads) {
    geo.bounds_min = glm::min(geo.bounds_min, q.center - below);
    geo.bounds_max = glm::max(geo.bounds_max, q.center + above);
  }
  // The shared quad index buffer is as wide as the largest vertex count it
  // serves: 65535 and not 65536 keeps index 0xFFFF free for primitive restart.
  geo.index_source = IndexSource::SharedQuads;
  geo.index_size = geo.vertex_count <= 65535 ? 2 : 4;
  geo.index_count = uint32_t(6 * quads.size());
  return geo;
}

std::vector<GeoBuffer> build_quads(const Mesh& mesh, const ProgramOptions& options,
                                   const char* program, bool trees) {
  if (std::string why = mesh_consistency_error(mesh); !why.empty())
    throw std::runtime_error(std::string(program) + ": inconsistent mesh: " + why);
  const bool color = !mesh.corner_color.empty();
  const glm::vec4 white(1.0f);
  std::map<uint32_t, std::vector<QuadSource>> slots;
  if (options.sprite_source == SpriteSource::faces) {
    for (size_t f = 0; f < mesh.face_count(); ++f) {
      glm::dvec4 sum(0.0);
      if (color)
        for (uint32_t c = mesh.face_begin[f]; c < mesh.face_begin[f + 1]; ++c)
          sum += glm::dvec4(mesh.corner_color[c]);
      const glm::vec4 mean = color ? glm::vec4(sum / double(mesh.face_size(f))) : white;
      slots[mesh.face_material[f]].push_back(
          {glm::vec3(face_centroid(mesh, f)), face_normal(mesh, f), mean});
    }
  } else {
    const size_t n = mesh.vertex_count();
    std::vector<uint32_t> slot_of(n, kInvalid), first_corner(n, kInvalid);
    for (uint32_t f = 0; f < mesh.face_count(); ++f)
      for (uint32_t c = mesh.face_begin[f]; c < mesh.face_begin[f + 1]; ++c) {
        const uint32_t v = mesh.corner_vertex[c];
        slot_of[v] = std::min(slot_of[v], mesh.face_material[f]);
        first_corner[v] = std::min(first_corner[v], c);
      }
    const std::vector<glm::vec3> normals = vertex_normals(mesh);
    for (size_t v = 0; v < n; ++v) {
      const glm::vec3 normal =
          glm::dot(normals[v], normals[v]) > 0.25f ? normals[v] : glm::vec3(0, 0, 1);
      const glm::vec4 c =
          color && first_corner[v] != kInvalid ? mesh.corner_color[first_corner[v]] : white;
      slots[slot_of[v] == kInvalid ? 0 : slot_of[v]].push_back({mesh.positions[v], normal, c});
    }
  }
  std::vector<GeoBuffer> out;
  out.reserve(slots.size());
  for (const auto& [slot, quads] : slots)
    out.push_back(build_slot(program, trees, slot, options.sprite_size, color, quads));
  return out;
}

}  // namespace

std::vector<GeoBuffer> build_sprites(const Mesh& mesh, const ProgramOptions& options) {
  return build_quads(mesh, options, "sprites", false);
}

std::vector<GeoBuffer> build_trees(const Mesh& mesh, const ProgramOptions& options) {
  return build_quads(mesh, options, "trees", true);
}

}  // namespace kiln
