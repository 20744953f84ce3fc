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
// (edges_by_slot). Quad k is vertices 4k..4k+3 with A the edge's lower-index
// mesh vertex and B the higher one: 4k = A side -1, 4k+1 = B side -1,
// 4k+2 = B side +1, 4k+3 = A side +1; own indices (4k, 4k+1, 4k+2),
// (4k, 4k+2, 4k+3). Layout (float32, 28 bytes): position (this end, xyz),
// other_end (the other end, xyz), side (-1 or +1). 16-bit indices up to 65535
// vertices, else 32-bit. Throws std::runtime_error on an inconsistent mesh.
std::vector<GeoBuffer> build_thicklines(const Mesh& mesh, const ProgramOptions& options);

}  // namespace kiln
