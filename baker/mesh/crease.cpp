#include "baker/mesh/crease.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "baker/mesh/adjacency.h"
#include "baker/mesh/face_geometry.h"

namespace kiln {
namespace {

// Merges sorted unique `edges` with `weight` into mesh.creases.
void merge_creases(Mesh& mesh, const std::vector<std::pair<uint32_t, uint32_t>>& edges,
                   float weight) {
  std::vector<EdgeCrease> out;
  out.reserve(mesh.creases.size() + edges.size());
  size_t i = 0, j = 0;
  while (i < mesh.creases.size() || j < edges.size()) {
    const bool take_old =
        j == edges.size() ||
        (i < mesh.creases.size() && std::pair{mesh.creases[i].a, mesh.creases[i].b} < edges[j]);
    if (take_old) {
      out.push_back(mesh.creases[i++]);
      continue;
    }
    if (i < mesh.creases.size() && std::pair{mesh.creases[i].a, mesh.creases[i].b} == edges[j])
      ++i;  // replaced
    if (weight > 0.0f) out.push_back({edges[j].first, edges[j].second, weight});
    ++j;
  }
  mesh.creases = std::move(out);
}

}  // namespace

size_t crease_edges_by_mask(Mesh& mesh, const std::vector<uint8_t>& vertex_mask, float weight) {
  const Adjacency adj = build_adjacency(mesh);
  // Adjacency numbers edges in (a, b) order, so the list comes out sorted.
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  for (uint32_t e = 0; e < adj.edge_count(); ++e) {
    uint32_t a, b;
    edge_vertices(mesh, adj, e, a, b);
    if (vertex_mask[a] && vertex_mask[b]) edges.push_back({a, b});
  }
  merge_creases(mesh, edges, std::clamp(weight, 0.0f, 10.0f));
  return edges.size();
}

size_t crease_edges_by_angle(Mesh& mesh, float degrees, float weight,
                             const std::vector<uint8_t>& vertex_mask) {
  const Adjacency adj = build_adjacency(mesh);
  std::vector<glm::vec3> normals(mesh.face_count());
  for (size_t f = 0; f < mesh.face_count(); ++f) normals[f] = face_normal(mesh, f);
  const float cos_limit = std::cos(glm::radians(degrees));
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  for (uint32_t e = 0; e < adj.edge_count(); ++e) {
    // Only manifold edges have a dihedral angle.
    const uint32_t c = adj.edge_corner[e], o = adj.opposite[c];
    if (o == kInvalid) continue;
    uint32_t a, b;
    edge_vertices(mesh, adj, e, a, b);
    const bool in_mask = vertex_mask.empty() || (vertex_mask[a] && vertex_mask[b]);
    if (in_mask && glm::dot(normals[adj.corner_face[c]], normals[adj.corner_face[o]]) < cos_limit)
      edges.push_back({a, b});
  }
  merge_creases(mesh, edges, std::clamp(weight, 0.0f, 10.0f));
  return edges.size();
}

}  // namespace kiln
