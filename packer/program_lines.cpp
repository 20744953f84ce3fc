#include "packer/program_lines.h"

#include <bit>
#include <cstring>
#include <stdexcept>
#include <string>

#include "baker/mesh/adjacency.h"
#include "packer/program_edges.h"

namespace kiln {

// Vertex and index bytes are little-endian in a GeoBuffer; they are written
// here by copying host values.
static_assert(std::endian::native == std::endian::little);

namespace {

struct LineVertex {
  float position[3];
  float other_end[3];
  float side;
};
constexpr uint32_t kStride = 28;
static_assert(sizeof(LineVertex) == kStride);

LineVertex line_vertex(const glm::vec3& p, const glm::vec3& q, float side) {
  return {{p.x, p.y, p.z}, {q.x, q.y, q.z}, side};
}

template <class Index>
void write_quads(std::vector<uint8_t>& out, size_t quads) {
  // The quad's two triangles, counter-clockwise in (along the edge, side).
  static constexpr uint32_t kQuad[6] = {0, 1, 2, 0, 2, 3};
  out.resize(quads * 6 * sizeof(Index));
  uint8_t* at = out.data();
  for (size_t q = 0; q < quads; ++q)
    for (uint32_t i : kQuad) {
      const Index v = Index(4 * q + i);
      std::memcpy(at, &v, sizeof(Index));
      at += sizeof(Index);
    }
}

GeoBuffer build_slot(const Mesh& mesh, const Adjacency& adj, uint32_t slot,
                     const std::vector<uint32_t>& edges) {
  if (edges.size() > UINT32_MAX / 6)
    throw std::runtime_error("thicklines: material slot " + std::to_string(slot) + " has " +
                             std::to_string(edges.size()) + " edges, too many for one GeoBuffer");
  GeoBuffer geo;
  geo.program = "thicklines";
  geo.material = slot;
  geo.primitive = Primitive::Triangles;
  geo.layout.attributes = {{"position", VertexFormat::Float32x3, 0},
                           {"other_end", VertexFormat::Float32x3, 12},
                           {"side", VertexFormat::Float32x1, 24}};
  geo.layout.stride = kStride;
  geo.vertex_count = uint32_t(4 * edges.size());
  geo.vertices.resize(size_t(geo.vertex_count) * kStride);
  uint8_t* at = geo.vertices.data();
  for (size_t k = 0; k < edges.size(); ++k) {
    uint32_t a, b;
    edge_vertices(mesh, adj, edges[k], a, b);
    const glm::vec3& pa = mesh.positions[a];
    const glm::vec3& pb = mesh.positions[b];
    // side is relative to the direction from position to other_end, so it
    // flips on B's vertices: A and B side -1 of A -> B, then B and A side +1.
    const LineVertex quad[4] = {line_vertex(pa, pb, -1.0f), line_vertex(pb, pa, 1.0f),
                                line_vertex(pb, pa, -1.0f), line_vertex(pa, pb, 1.0f)};
    std::memcpy(at, quad, sizeof(quad));
    at += sizeof(quad);
    if (k == 0) geo.bounds_min = geo.bounds_max = pa;
    geo.bounds_min = glm::min(glm::min(geo.bounds_min, pa), pb);
    geo.bounds_max = glm::max(glm::max(geo.bounds_max, pa), pb);
  }
  // 65535 and not 65536: index 0xFFFF stays free for primitive restart.
  geo.index_source = IndexSource::Own;
  geo.index_size = geo.vertex_count <= 65535 ? 2 : 4;
  geo.index_count = uint32_t(6 * edges.size());
  if (geo.index_size == 2)
    write_quads<uint16_t>(geo.indices, edges.size());
  else
    write_quads<uint32_t>(geo.indices, edges.size());
  return geo;
}

}  // namespace

std::vector<GeoBuffer> build_thicklines(const Mesh& mesh, const ProgramOptions&) {
  if (std::string why = mesh_consistency_error(mesh); !why.empty())
    throw std::runtime_error("thicklines: inconsistent mesh: " + why);
  const Adjacency adj = build_adjacency(mesh);
  std::vector<GeoBuffer> out;
  for (const auto& [slot, edges] : edges_by_slot(mesh, adj))
    out.push_back(build_slot(mesh, adj, slot, edges));
  return out;
}

}  // namespace kiln
