// Merging vertices that share a position.
#pragma once

#include "baker/mesh/compact.h"
#include "baker/mesh/mesh.h"

namespace kiln {

// Merges vertices by position. With epsilon 0, vertices at exactly the same
// position (0 == -0) merge. With epsilon > 0 the rule is greedy in index
// order: each vertex joins the lowest-index earlier representative within
// distance epsilon, else becomes a representative itself; a merged vertex
// takes its representative's position (nothing is averaged, so the result
// does not depend on how vertices cluster further). Corner attributes stay
// per corner, so UV and normal seams survive. Consecutive corners of a face
// that land on one vertex become one corner (the first is kept); faces left
// with fewer than 3 corners or degenerate are removed, then unused vertices.
// A merged vertex is selected if any of its vertices was; creases are
// remapped (the highest weight wins where two land on one edge). Returns
// old -> new indices (every merged vertex maps to its welded vertex); epsilon
// must be >= 0.
IDRemap weld_by_position(Mesh& mesh, float epsilon);

// The representative of every vertex under weld_by_position's rule (itself
// for a representative), without changing the mesh.
std::vector<uint32_t> weld_representatives(const Mesh& mesh, float epsilon);

}  // namespace kiln
