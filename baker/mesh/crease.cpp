#include "baker/mesh/crease.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "baker/mesh/face_geometry.h"

namespace kiln {
namespace {

// One half-edge seen as its undirected edge, with its face.
struct HalfEdge {
  uint32_t a, b, face;
};

// Every half-edge, grouped by undirected edge (a < b) in (a, b, face) order.
std::vector<HalfEdge> sorted_half_edges(const Mesh& mesh) {
  std::vector<HalfEdge> h;
  h.reserve(mesh.corner_count());
  for (size_t f = 0; f < mesh.face_count(); ++f) {
    const uint32_t begin = mesh.face_begin[f], n = mesh.face_size(f);
    for (uint32_t i = 0; i < n; ++i) {
      const uint32_t u = mesh.corner_vertex[begin + i];
      const uint32_t v = mesh.corner_vertex[begin + (i + 1) % n];
      h.push_back({std::min(u, v), std::max(u, v), uint32_t(f)});
    }
  }
  std::sort(h.begin(), h.end(), [](const HalfEdge& x, const HalfEdge& y) {
    return x.a != y.a ? x.a < y.a : x.b != y.b ? x.b < y.b : x.face < y.face;
  });
  return h;
}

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
  const std::vector<HalfEdge> h = sorted_half_edges(mesh);
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  for (size_t i = 0; i < h.size(); ++i) {
    if (i > 0 && h[i].a == h[i - 1].a && h[i].b == h[i - 1].b) continue;
    if (vertex_mask[h[i].a] && vertex_mask[h[i].b]) edges.push_back({h[i].a, h[i].b});
  }
  merge_creases(mesh, edges, std::clamp(weight, 0.0f, 10.0f));
  return edges.size();
}

size_t crease_edges_by_angle(Mesh& mesh, float degrees, float weight,
                             const std::vector<uint8_t>& vertex_mask) {
  std::vector<glm::vec3> normals(mesh.face_count());
  for (size_t f = 0; f < mesh.face_count(); ++f) normals[f] = face_normal(mesh, f);
  const float cos_limit = std::cos(glm::radians(degrees));
  const std::vector<HalfEdge> h = sorted_half_edges(mesh);
  std::vector<std::pair<uint32_t, uint32_t>> edges;
  for (size_t i = 0; i < h.size();) {
    size_t j = i + 1;
    while (j < h.size() && h[j].a == h[i].a && h[j].b == h[i].b) ++j;
    const bool in_mask = vertex_mask.empty() || (vertex_mask[h[i].a] && vertex_mask[h[i].b]);
    if (j - i == 2 && in_mask && glm::dot(normals[h[i].face], normals[h[i + 1].face]) < cos_limit)
      edges.push_back({h[i].a, h[i].b});
    i = j;
  }
  merge_creases(mesh, edges, std::clamp(weight, 0.0f, 10.0f));
  return edges.size();
}

}  // namespace kiln
