// The `static` mesh-preparation program.
#pragma once

#include <vector>

#include "baker/mesh/mesh.h"
#include "packer/geobuffer.h"

namespace kiln {

// Triangulates `mesh` (faces fan-split), deduplicates vertices over all corner
// attributes, orders them for the vertex cache and vertex fetch
// (meshoptimizer), and returns one GeoBuffer per material slot that has faces,
// in slot order. Layout: position, normal, uv0 as float32; missing normals are
// computed flat, missing UVs are zero. 16-bit indices up to 65535 vertices,
// else 32-bit.
std::vector<GeoBuffer> build_static(const Mesh& mesh);

}  // namespace kiln
