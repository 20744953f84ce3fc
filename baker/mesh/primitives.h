// Primitive shapes: closed, welded 2-manifolds with counter-clockwise front
// faces (glTF: right-handed, Y up), centred on the origin.
#pragma once

#include <glm/glm.hpp>

#include "baker/mesh/mesh.h"

namespace kiln {

// A box of the given size with segments x segments quads per side. Vertices on
// the shared edges and corners are welded (8 vertices at 1 segment); normals
// are flat per side; each side's UVs span [0, 1], upright seen from outside
// (the top's up is -Z, the bottom's +Z). Requires segments >= 1.
Mesh make_cube(glm::vec3 size, int segments);

// A UV sphere with `segments` vertices around and `rings` bands from pole to
// pole (+Y first). Each pole is one vertex ringed by a triangle fan, quads
// elsewhere; the seam at u = 0 shares its vertices, with u = 1 on the corners
// of its second side. Normals are smooth. Requires segments >= 3, rings >= 2.
Mesh make_sphere(float radius, int segments, int rings);

}  // namespace kiln
