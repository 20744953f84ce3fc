#include "packer/program_shadow.h"

#include <bit>
#include <cstring>
#include <stdexcept>
#include <string>

#include <fmt/format.h>

#include "baker/mesh/adjacency.h"
#include "baker/mesh/face_geometry.h"
#include "baker/mesh/mesh_ids.h"
#include "baker/mesh/triangulate.h"

namespace kiln {

// Vertex, index and stream bytes are little-endian in a GeoBuffer; they are
// written here by copying host values.
static_assert(std::endian::native == std::endian::little);

namespace {

std::string describe_edge(const Mesh& mesh, const Adjacency& adj, uint32_t e) {
  uint32_t a, b;
  edge_vertices(mesh, adj, e, a, b);
  const glm::vec3& pa = mesh.positions[a];
  const glm::vec3& pb = mesh.positions[b];
  return fmt::format("between vertices {} ({}, {}, {}) and {} ({}, {}, {})", a, pa.x, pa.y, pa.z, b,
                     pb.x, pb.y, pb.z);
}

// Throws unless every edge has exactly two corners running opposite ways.
void require_closed_manifold(const Mesh& mesh, const Adjacency& adj) {
  size_t open = 0, nonmanifold = 0;
  uint32_t first_open = kInvalid, first_nonmanifold = kInvalid;
  for (uint32_t e = 0; e < adj.edge_count(); ++e) {
    if (adj.edge_uses[e] == 1) {
      if (open++ == 0) first_open = e;
    } else if (adj.edge_uses[e] != 2 || adj.opposite[adj.edge_corner[e]] == kInvalid) {
      if (nonmanifold++ == 0) first_nonmanifold = e;
    }
  }
  if (open == 0 && nonmanifold == 0) return;
  std::string why = "shadow needs a closed 2-manifold mesh";
  if (open)
    why += fmt::format("; {} open (boundary) edge{}, the first {}", open, open == 1 ? "" : "s",
                       describe_edge(mesh, adj, first_open));
  if (nonmanifold)
    why += fmt::format("; {} non-manifold edge{}, the first {}", nonmanifold,
                       nonmanifold == 1 ? "" : "s", describe_edge(mesh, adj, first_nonmanifold));
  throw std::runtime_error(why);
}

template <class T>
void append(std::vector<uint8_t>& out, const T& value) {
  const size_t at = out.size();
  out.resize(at + sizeof(T));
  std::memcpy(out.data() + at, &value, sizeof(T));
}

}  // namespace

std::vector<GeoBuffer> build_shadow(const Mesh& mesh, const ProgramOptions&) {
  if (std::string why = mesh_consistency_error(mesh); !why.empty())
    throw std::runtime_error("shadow: inconsistent mesh: " + why);
  if (mesh.face_count() == 0) return {};
  const size_t n = mesh.vertex_count();
  if (n > UINT32_MAX / 2)
    throw std::runtime_error(fmt::format("shadow: {} vertices, too many for one GeoBuffer", n));
  const Adjacency adj = build_adjacency(mesh);
  require_closed_manifold(mesh, adj);

  GeoBuffer geo;
  geo.program = "shadow";
  geo.material = 0;
  geo.primitive = Primitive::Triangles;
  geo.layout.attributes = {{"position", VertexFormat::Float32x4, 0}};
  geo.layout.stride = 16;
  geo.vertex_count = uint32_t(2 * n);
  geo.vertices.reserve(size_t(geo.vertex_count) * 16);
  for (float w : {1.0f, 0.0f})
    for (const glm::vec3& p : mesh.positions) append(geo.vertices, glm::vec4(p, w));
  geo.bounds_min = geo.bounds_max = mesh.positions[0];
  for (const glm::vec3& p : mesh.positions) {
    geo.bounds_min = glm::min(geo.bounds_min, p);
    geo.bounds_max = glm::max(geo.bounds_max, p);
  }

  // Light cap: the faces' triangles over the w = 1 copies.
  std::vector<uint32_t> cap;
  cap.reserve(3 * (mesh.corner_count() - 2 * mesh.face_count()));
  for (size_t f = 0; f < mesh.face_count(); ++f) {
    const uint32_t begin = mesh.face_begin[f];
    if (mesh.face_size(f) == 3) {
      for (uint32_t c = begin; c < begin + 3; ++c) cap.push_back(mesh.corner_vertex[c]);
      continue;
    }
    for (uint32_t i : triangulate_face(mesh, f)) cap.push_back(mesh.corner_vertex[begin + i]);
  }
  if (cap.size() > UINT32_MAX)
    throw std::runtime_error(
        fmt::format("shadow: {} triangles, too many for one GeoBuffer", cap.size() / 3));
  geo.index_source = IndexSource::Own;
  // 65535 and not 65536: index 0xFFFF stays free for primitive restart.
  geo.index_size = geo.vertex_count <= 65535 ? 2 : 4;
  geo.index_count = uint32_t(cap.size());
  geo.indices.reserve(cap.size() * geo.index_size);
  for (uint32_t v : cap) {
    if (geo.index_size == 2)
      append(geo.indices, uint16_t(v));
    else
      append(geo.indices, v);
  }

  GeoStream planes;
  planes.name = "planes";
  planes.layout.attributes = {{"plane", VertexFormat::Float32x4, 0}};
  planes.layout.stride = 16;
  planes.count = uint32_t(mesh.face_count());
  planes.bytes.reserve(size_t(planes.count) * 16);
  for (size_t f = 0; f < mesh.face_count(); ++f) {
    const glm::vec3 normal = face_normal(mesh, f);
    const double d = -glm::dot(glm::dvec3(normal), face_centroid(mesh, f));
    append(planes.bytes, glm::vec4(normal, float(d)));
  }

  GeoStream edges;
  edges.name = "edges";
  edges.layout.attributes = {{"edge", VertexFormat::Uint32x4, 0}};
  edges.layout.stride = 16;
  edges.count = uint32_t(adj.edge_count());
  edges.bytes.reserve(size_t(edges.count) * 16);
  for (uint32_t e = 0; e < adj.edge_count(); ++e) {
    uint32_t c = adj.edge_corner[e];
    uint32_t o = adj.opposite[c];
    // The corner of f0 runs from the lower vertex to the higher one.
    if (mesh.corner_vertex[c] > mesh.corner_vertex[o]) std::swap(c, o);
    const uint32_t record[4] = {mesh.corner_vertex[c], mesh.corner_vertex[o], adj.corner_face[c],
                                adj.corner_face[o]};
    append(edges.bytes, record);
  }
  geo.streams.push_back(std::move(planes));
  geo.streams.push_back(std::move(edges));

  std::vector<GeoBuffer> out;
  out.push_back(std::move(geo));
  return out;
}

}  // namespace kiln
