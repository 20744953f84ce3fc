// Half-edge connectivity derived from a Mesh's faces. The Mesh stays the one
// source of truth; an Adjacency is a read-only index over it.
//
// Staleness: an Adjacency describes the topology (face_begin, corner_vertex)
// it was built from. Any edit of those arrays makes it stale; the rule is that
// whoever edits topology rebuilds (build_adjacency is cheap). `matches` is a
// cheap guard on element counts that catches most stale uses (the Walker
// asserts it in debug builds); it cannot see an edit that keeps the counts.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "baker/mesh/huge_pages.h"
#include "baker/mesh/mesh.h"
#include "baker/mesh/mesh_ids.h"

namespace kiln {

struct Adjacency {
  // Per half-edge (= corner): the opposite half-edge, kInvalid on boundary
  // edges and on non-manifold edges (more than two corners, or two running
  // the same way).
  HugeVector<uint32_t> opposite;
  // Per corner: its face.
  HugeVector<uint32_t> corner_face;
  // Per vertex: one outgoing half-edge, kInvalid if no face uses the vertex.
  // It is the lowest-index outgoing half-edge without an opposite if there is
  // one (so circulating from it covers a boundary fan), else the lowest-index
  // outgoing half-edge.
  HugeVector<uint32_t> vertex_corner;
  // Per corner: its undirected edge. Edges are numbered in (min vertex,
  // max vertex) order, the order of Mesh::creases.
  HugeVector<uint32_t> corner_edge;
  // Per edge: its lowest-index corner, and how many corners use it.
  HugeVector<uint32_t> edge_corner;
  HugeVector<uint32_t> edge_uses;

  // Workspace of build_adjacency, kept so that rebuilding into the same
  // Adjacency allocates nothing once its arrays have grown; no meaning after.
  HugeVector<uint32_t> build_scratch;

  // The element counts of the mesh this was built from.
  size_t built_vertices = 0, built_faces = 0, built_corners = 0;

  size_t edge_count() const { return edge_corner.size(); }
  // True when `mesh` has the counts this was built from (see staleness above).
  bool matches(const Mesh& mesh) const {
    return mesh.vertex_count() == built_vertices && mesh.face_count() == built_faces &&
           mesh.corner_count() == built_corners;
  }
};

// The most corners build_adjacency accepts (it flags corner indices in their
// top bit while building).
constexpr size_t kMaxAdjacencyCorners = (size_t(1) << 31) - 1;

// Builds the adjacency by bucketing half-edges by their lower vertex (a
// counting sort) and sorting each bucket by (upper vertex, corner); no hash
// maps. Parallel over buckets; the result does not depend on thread count.
// The mesh must be consistent (mesh_consistency_error empty); throws
// std::length_error above kMaxAdjacencyCorners.
Adjacency build_adjacency(const Mesh& mesh);

// The same, into `adj`, reusing its arrays' capacity: rebuilding after an edit
// allocates (and page-faults) nothing when the mesh did not grow.
void build_adjacency(const Mesh& mesh, Adjacency& adj);

// The corner after / before c in its face (the half-edge that continues /
// precedes half-edge c).
inline uint32_t next_corner(const Mesh& mesh, const Adjacency& adj, uint32_t c) {
  const uint32_t f = adj.corner_face[c];
  return c + 1 == mesh.face_begin[f + 1] ? mesh.face_begin[f] : c + 1;
}
inline uint32_t prev_corner(const Mesh& mesh, const Adjacency& adj, uint32_t c) {
  const uint32_t f = adj.corner_face[c];
  return c == mesh.face_begin[f] ? mesh.face_begin[f + 1] - 1 : c - 1;
}

// The two vertices of edge e, lower first.
inline void edge_vertices(const Mesh& mesh, const Adjacency& adj, uint32_t e, uint32_t& a,
                          uint32_t& b) {
  const uint32_t c = adj.edge_corner[e];
  a = mesh.corner_vertex[c];
  b = mesh.corner_vertex[next_corner(mesh, adj, c)];
  if (a > b) std::swap(a, b);
}

// Per edge: its crease weight from mesh.creases (0 where none is listed).
// Creases on vertex pairs that are not edges are ignored.
std::vector<float> edge_crease_weights(const Mesh& mesh, const Adjacency& adj);

}  // namespace kiln
