#include "baker/mesh/validate.h"

#include <algorithm>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>
#include <tbb/partitioner.h>

#include "baker/mesh/adjacency.h"
#include "baker/mesh/face_geometry.h"
#include "baker/mesh/walker.h"

namespace kiln {

bool MeshValidation::closed_manifold() const {
  return boundary_edges == 0 && nonmanifold_edges == 0 && nonmanifold_vertices == 0 &&
         degenerate_faces == 0;
}

long MeshValidation::euler_characteristic() const {
  return long(vertices - unused_vertices) - long(edges) + long(faces);
}

std::string MeshValidation::summary() const {
  std::string s = std::to_string(vertices) + " vertices, " + std::to_string(edges) + " edges, " +
                  std::to_string(faces) + " faces; ";
  s += std::to_string(boundary_edges) + " boundary edges, ";
  s += std::to_string(nonmanifold_edges) + " non-manifold edges, ";
  s += std::to_string(nonmanifold_vertices) + " non-manifold vertices, ";
  s += std::to_string(degenerate_faces) + " degenerate faces, ";
  s += std::to_string(unused_vertices) + " unused vertices; Euler characteristic ";
  s += std::to_string(euler_characteristic());
  return s;
}

bool is_degenerate_face(const Mesh& mesh, size_t f) {
  const uint32_t b = mesh.face_begin[f], n = mesh.face_size(f);
  const uint32_t* v = mesh.corner_vertex.data() + b;
  if (n <= 8) {
    for (uint32_t i = 0; i < n; ++i)
      for (uint32_t j = i + 1; j < n; ++j)
        if (v[i] == v[j]) return true;
  } else {
    std::vector<uint32_t> s(v, v + n);
    std::sort(s.begin(), s.end());
    if (std::adjacent_find(s.begin(), s.end()) != s.end()) return true;
  }
  double longest2 = 0.0;
  for (uint32_t i = 0; i < n; ++i) {
    const glm::dvec3 d =
        glm::dvec3(mesh.positions[v[(i + 1) % n]]) - glm::dvec3(mesh.positions[v[i]]);
    longest2 = std::max(longest2, glm::dot(d, d));
  }
  return glm::length(face_area_vector(mesh, f)) <= 1e-7 * longest2;
}

MeshValidation validate_mesh(const Mesh& mesh) {
  const Adjacency adj = build_adjacency(mesh);
  MeshValidation r;
  r.vertices = mesh.vertex_count();
  r.faces = mesh.face_count();
  r.edges = adj.edge_count();
  for (size_t e = 0; e < adj.edge_count(); ++e) {
    const uint32_t uses = adj.edge_uses[e];
    if (uses == 1)
      ++r.boundary_edges;
    else if (uses > 2 || adj.opposite[adj.edge_corner[e]] == kInvalid)
      ++r.nonmanifold_edges;
  }

  std::vector<uint32_t> corners_at(mesh.vertex_count(), 0);
  for (uint32_t v : mesh.corner_vertex) ++corners_at[v];
  using Counts = std::pair<size_t, size_t>;  // (non-manifold, unused)
  const Counts vc = tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, mesh.vertex_count(), 4096), Counts{0, 0},
      [&](const tbb::blocked_range<size_t>& range, Counts acc) {
        for (size_t v = range.begin(); v != range.end(); ++v) {
          if (corners_at[v] == 0) {
            ++acc.second;
            continue;
          }
          uint32_t fan = 0;
          for_each_vertex_corner(mesh, adj, uint32_t(v), [&](uint32_t) { ++fan; });
          if (fan != corners_at[v]) ++acc.first;
        }
        return acc;
      },
      [](Counts a, Counts b) {
        return Counts{a.first + b.first, a.second + b.second};
      },
      tbb::static_partitioner());
  r.nonmanifold_vertices = vc.first;
  r.unused_vertices = vc.second;

  r.degenerate_faces = tbb::parallel_reduce(
      tbb::blocked_range<size_t>(0, mesh.face_count(), 4096), size_t(0),
      [&](const tbb::blocked_range<size_t>& range, size_t acc) {
        for (size_t f = range.begin(); f != range.end(); ++f) acc += is_degenerate_face(mesh, f);
        return acc;
      },
      [](size_t a, size_t b) { return a + b; }, tbb::static_partitioner());
  return r;
}

}  // namespace kiln
