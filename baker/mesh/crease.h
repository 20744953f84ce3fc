// Edge creases: which edges subdivision keeps sharp (Mesh::creases).
#pragma once

#include <cstdint>
#include <vector>

#include "baker/mesh/mesh.h"

namespace kiln {

// Sets crease `weight` (0..10; 0 removes the crease) on every edge whose two
// vertices both have a non-zero entry in vertex_mask (one per vertex). Keeps
// Mesh::creases sorted, unique, a < b. Returns the number of edges set.
size_t crease_edges_by_mask(Mesh& mesh, const std::vector<uint8_t>& vertex_mask, float weight);

// Sets crease `weight` on every manifold edge (two faces, opposite windings)
// whose face normals differ by more than `degrees`. Edges of vertex_mask-unselected vertices are
// left alone when vertex_mask is non-empty. Returns the number of edges set.
size_t crease_edges_by_angle(Mesh& mesh, float degrees, float weight,
                             const std::vector<uint8_t>& vertex_mask = {});

}  // namespace kiln
