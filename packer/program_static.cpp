#include "packer/program_static.h"

#include "baker/mesh/face_geometry.h"
#include "baker/mesh/triangulate.h"

#include <bit>
#include <cmath>
#include <cstring>
#include <map>
#include <stdexcept>

#include <meshoptimizer.h>

namespace kiln {

// Vertex and index bytes are little-endian in a GeoBuffer; they are written
// here by copying host values.
static_assert(std::endian::native == std::endian::little);

namespace {

// One interleaved vertex of the `static` layout.
struct StaticVertex {
  float position[3];
  float normal[3];
  float uv0[2];
};
constexpr uint32_t kStride = 32;
static_assert(sizeof(StaticVertex) == kStride);

VertexLayout static_layout() {
  VertexLayout layout;
  layout.attributes = {{"position", VertexFormat::Float32x3, 0},
                       {"normal", VertexFormat::Float32x3, 12},
                       {"uv0", VertexFormat::Float32x2, 24}};
  layout.stride = kStride;
  return layout;
}

// Adding +0 turns -0 into +0, so that corners differing only in the sign of a
// zero deduplicate (meshopt compares bytes).
float canonical(float v) {
  return v + 0.0f;
}

StaticVertex make_vertex(const Mesh& mesh, uint32_t corner, const glm::vec3& flat_normal) {
  const glm::vec3& p = mesh.positions[mesh.corner_vertex[corner]];
  const glm::vec3 n = mesh.corner_normal.empty() ? flat_normal : mesh.corner_normal[corner];
  const glm::vec2 t = mesh.corner_uv0.empty() ? glm::vec2(0.0f) : mesh.corner_uv0[corner];
  return {{canonical(p.x), canonical(p.y), canonical(p.z)},
          {canonical(n.x), canonical(n.y), canonical(n.z)},
          {canonical(t.x), canonical(t.y)}};
}

GeoBuffer build_slot(const Mesh& mesh, uint32_t slot, const std::vector<uint32_t>& faces) {
  // Unindexed triangle corners. Faces go through triangulate_face, which fans
  // convex faces from their first corner and ear-clips the rest, so a
  // non-convex polygon is covered exactly once.
  std::vector<StaticVertex> corners;
  const bool flat = mesh.corner_normal.empty();
  for (uint32_t f : faces) {
    const uint32_t begin = mesh.face_begin[f];
    const glm::vec3 n = flat ? face_normal(mesh, f) : glm::vec3(0.0f);
    if (mesh.face_size(f) == 3) {
      for (uint32_t i = 0; i < 3; ++i) corners.push_back(make_vertex(mesh, begin + i, n));
      continue;
    }
    for (uint32_t i : triangulate_face(mesh, f)) corners.push_back(make_vertex(mesh, begin + i, n));
  }
  const size_t index_count = corners.size();
  if (index_count > UINT32_MAX)
    throw std::runtime_error("static: material slot " + std::to_string(slot) + " has " +
                             std::to_string(index_count / 3) +
                             " triangles, too many for one GeoBuffer");

  std::vector<unsigned int> remap(index_count);
  const size_t vertex_count = meshopt_generateVertexRemap(remap.data(), nullptr, index_count,
                                                          corners.data(), index_count, kStride);
  std::vector<StaticVertex> vertices(vertex_count);
  meshopt_remapVertexBuffer(vertices.data(), corners.data(), index_count, kStride, remap.data());
  std::vector<unsigned int> indices(index_count);
  meshopt_remapIndexBuffer(indices.data(), nullptr, index_count, remap.data());
  meshopt_optimizeVertexCache(indices.data(), indices.data(), index_count, vertex_count);
  meshopt_optimizeVertexFetch(vertices.data(), indices.data(), index_count, vertices.data(),
                              vertex_count, kStride);

  GeoBuffer geo;
  geo.program = "static";
  geo.material = slot;
  geo.primitive = Primitive::Triangles;
  geo.layout = static_layout();
  geo.vertex_count = uint32_t(vertex_count);
  geo.vertices.resize(vertex_count * kStride);
  std::memcpy(geo.vertices.data(), vertices.data(), geo.vertices.size());
  // 65535 and not 65536: index 0xFFFF stays free for primitive restart.
  geo.index_size = vertex_count <= 65535 ? 2 : 4;
  geo.index_count = uint32_t(index_count);
  geo.indices.resize(index_count * geo.index_size);
  if (geo.index_size == 2) {
    for (size_t i = 0; i < index_count; ++i) {
      const uint16_t v = uint16_t(indices[i]);
      std::memcpy(geo.indices.data() + 2 * i, &v, 2);
    }
  } else {
    std::memcpy(geo.indices.data(), indices.data(), index_count * 4);
  }

  geo.bounds_min =
      glm::vec3(vertices[0].position[0], vertices[0].position[1], vertices[0].position[2]);
  geo.bounds_max = geo.bounds_min;
  for (const StaticVertex& v : vertices) {
    const glm::vec3 p(v.position[0], v.position[1], v.position[2]);
    geo.bounds_min = glm::min(geo.bounds_min, p);
    geo.bounds_max = glm::max(geo.bounds_max, p);
  }
  return geo;
}

}  // namespace

std::vector<GeoBuffer> build_static(const Mesh& mesh) {
  if (std::string why = mesh_consistency_error(mesh); !why.empty())
    throw std::runtime_error("static: inconsistent mesh: " + why);

  // Faces per material slot, in face order; the map keeps slots ascending
  // without allocating for slot numbers that are never used.
  std::map<uint32_t, std::vector<uint32_t>> slots;
  for (size_t f = 0; f < mesh.face_count(); ++f)
    slots[mesh.face_material[f]].push_back(uint32_t(f));

  std::vector<GeoBuffer> out;
  out.reserve(slots.size());
  for (const auto& [slot, faces] : slots) out.push_back(build_slot(mesh, slot, faces));
  return out;
}

}  // namespace kiln
