// The `sprites` and `trees` mesh-preparation programs: one camera-facing
// quad per mesh vertex or face centre, expanded by a shader.
#pragma once

#include <vector>

#include "baker/mesh/mesh.h"
#include "packer/geobuffer.h"
#include "packer/programs.h"

namespace kiln {

// One quad per vertex (options.sprite_source == vertices; a vertex goes to the
// lowest material slot of the faces using it, an unused vertex to slot 0) or
// per face (faces: at the face's centroid, in the face's slot). One GeoBuffer
// per slot with quads, in slot order, quads in vertex or face order. Quad q is
// vertices 4q..4q+3 with index_source SharedQuads (index_count 6 * quads,
// triangles (0, 1, 2), (0, 2, 3)). Layout (float32): center (xyz), corner
// (xy: (-1, -1), (1, -1), (1, 1), (-1, 1)), size (options.sprite_size), uv0
// ((0, 0), (1, 0), (1, 1), (0, 1)), normal (xyz: the vertex normal, or the
// face normal), then color0 (RGBA) when the mesh has corner colours: the
// vertex's first corner's, or the mean of the face's corners. The shader puts
// a vertex at view-space centre + vec3(corner * size / 2, 0), so a quad is
// size wide and tall. Bounds hold every orientation of the quads. Throws
// std::runtime_error on an inconsistent mesh.
std::vector<GeoBuffer> build_sprites(const Mesh& mesh, const ProgramOptions& options);

// Like sprites, the same layout, but corner is (-1, 0), (1, 0), (1, 1), (-1, 1):
// the quad's base sits at the point and it turns only about the world +Y axis
// through center. The shader puts a vertex at world center +
// corner.x * size / 2 * right + corner.y * size * (0, 1, 0), right being the
// horizontal unit vector normalize(cross((0, 1, 0), eye - center)).
std::vector<GeoBuffer> build_trees(const Mesh& mesh, const ProgramOptions& options);

}  // namespace kiln
