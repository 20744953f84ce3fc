// The `thicklines` mesh-preparation program: every unique edge of a mesh as
// a quad that a shader widens in screen space.
#pragma once

#include <vector>

#include "baker/mesh/mesh.h"
#include "packer/geobuffer.h"
#include "packer/programs.h"

namespace kiln {

// One GeoBuffer per material slot with faces, in slot order, primitive
// Triangles: one quad per edge of the slot's faces, in adjacency edge order
// (edges_by_slot). Layout (float32, 28 bytes): position (this end, xyz),
// other_end (the other end, xyz), side (-1 or +1). A shader offsets a vertex
// by side * width / 2 along perp(d) = (-d.y, d.x), d the screen direction from
// position to other_end. Quad k is vertices 4k..4k+3 with A the edge's
// lower-index mesh vertex and B the higher one: 4k = (A, B, -1),
// 4k+1 = (B, A, +1), 4k+2 = (B, A, -1), 4k+3 = (A, B, +1), so that 4k, 4k+1
// lie to the right of A -> B and 4k+2, 4k+3 to its left; own indices
// (4k, 4k+1, 4k+2), (4k, 4k+2, 4k+3), counter-clockwise on screen. 16-bit
// indices up to 65535 vertices, else 32-bit. Throws std::runtime_error on an
// inconsistent mesh.
std::vector<GeoBuffer> build_thicklines(const Mesh& mesh, const ProgramOptions& options);

}  // namespace kiln
