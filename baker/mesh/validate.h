// Topological and geometric checks of a Mesh: counts of what makes a mesh
// open, non-manifold or degenerate, for tests and error messages.
#pragma once

#include <cstddef>
#include <string>

#include "baker/mesh/mesh.h"

namespace kiln {

struct MeshValidation {
  size_t vertices = 0, edges = 0,
         faces = 0;           // edges = unique undirected vertex pairs used by faces
  size_t boundary_edges = 0;  // edges used by exactly one face corner
  size_t nonmanifold_edges =
      0;  // edges used by more than two corners, or twice in the same direction
  size_t nonmanifold_vertices = 0;  // vertices whose faces do not form a single fan
  size_t degenerate_faces = 0;      // zero area or repeated vertex
  size_t unused_vertices = 0;
  // No boundary, non-manifold edges or vertices, degenerate faces (unused
  // vertices are allowed).
  bool closed_manifold() const;
  // V - E + F over used vertices: 2 for a closed sphere-like surface.
  long euler_characteristic() const;
  // One line for error messages, every count named.
  std::string summary() const;
};

// Counts every property above. The mesh must be consistent
// (mesh_consistency_error empty). `vertices` counts all vertices, used or not.
MeshValidation validate_mesh(const Mesh& mesh);

// True when face f repeats a vertex or has no area: its area is at most 1e-7
// times its longest edge squared, which is what float rounding leaves of
// collinear corners.
bool is_degenerate_face(const Mesh& mesh, size_t f);

}  // namespace kiln
