// A GEL-style immutable walker over a Mesh + Adjacency: each step returns a
// new Walker on another half-edge (= corner). Cheap to copy; holds pointers,
// so the mesh and adjacency must outlive it and the adjacency must be current
// (see adjacency.h on staleness).
#pragma once

#include <cassert>
#include <cstdint>

#include "baker/mesh/adjacency.h"
#include "baker/mesh/mesh.h"
#include "baker/mesh/mesh_ids.h"

namespace kiln {

class Walker {
 public:
  Walker(const Mesh& mesh, const Adjacency& adj, uint32_t halfedge)
      : mesh_(&mesh), adj_(&adj), h_(halfedge) {
    assert(adj.matches(mesh));
  }
  Walker(const Mesh& mesh, const Adjacency& adj, HalfEdgeId h) : Walker(mesh, adj, h.idx) {}

  // False after opposite() on a boundary or non-manifold edge; every other
  // call requires a valid walker.
  bool valid() const { return h_ != kInvalid; }

  Walker next() const { return at(next_corner(*mesh_, *adj_, h_)); }
  Walker prev() const { return at(prev_corner(*mesh_, *adj_, h_)); }
  Walker opposite() const { return at(adj_->opposite[h_]); }
  // The next outgoing half-edge around vertex(), counter-clockwise seen from
  // the front; invalid at a boundary.
  Walker circulate() const { return prev().opposite(); }

  uint32_t halfedge() const { return h_; }
  // The vertex the half-edge starts at (its corner's vertex) and ends at.
  uint32_t vertex() const { return mesh_->corner_vertex[h_]; }
  uint32_t to_vertex() const { return mesh_->corner_vertex[next_corner(*mesh_, *adj_, h_)]; }
  uint32_t face() const { return adj_->corner_face[h_]; }
  uint32_t edge() const { return adj_->corner_edge[h_]; }
  // True when the half-edge has no opposite (boundary or non-manifold edge).
  bool is_boundary() const { return adj_->opposite[h_] == kInvalid; }

  bool operator==(const Walker& o) const { return h_ == o.h_; }

 private:
  Walker at(uint32_t h) const {
    Walker w = *this;
    w.h_ = h;
    return w;
  }

  const Mesh* mesh_;
  const Adjacency* adj_;
  uint32_t h_;
};

// Calls fn(corner) for each corner of face f, in order.
template <class F>
void for_each_face_corner(const Mesh& mesh, uint32_t f, F&& fn) {
  for (uint32_t c = mesh.face_begin[f]; c < mesh.face_begin[f + 1]; ++c) fn(c);
}

// Calls fn(corner) for the corners (= outgoing half-edges) around vertex v,
// counter-clockwise seen from the front, starting at adj.vertex_corner[v]:
// the whole fan of a manifold vertex, interior or boundary. On a non-manifold
// vertex only the fan holding vertex_corner[v]. Nothing for an unused vertex.
template <class F>
void for_each_vertex_corner(const Mesh& mesh, const Adjacency& adj, uint32_t v, F&& fn) {
  const uint32_t start = adj.vertex_corner[v];
  if (start == kInvalid) return;
  uint32_t h = start;
  do {
    fn(h);
    h = adj.opposite[prev_corner(mesh, adj, h)];
  } while (h != kInvalid && h != start);
}

}  // namespace kiln
