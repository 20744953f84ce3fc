// Splitting faces into triangles.
#pragma once

#include <cstdint>
#include <vector>

#include "baker/mesh/mesh.h"

namespace kiln {

// Corner triples (indices into face f's corners, 0-based from face_begin[f])
// covering face f exactly, counter-clockwise like the face: face_size - 2 of
// them. The face is projected on the plane of its Newell normal; a convex
// projection becomes a fan from corner 0, any other one is ear-clipped (a
// reflex or degenerate polygon with no clean ear clips its most convex corner,
// so every face gives a full set of triangles).
std::vector<uint32_t> triangulate_face(const Mesh& mesh, size_t f);

// Replaces every face of more than 3 corners by its triangulate_face triangles
// (triangles stay as they are), in face order. Vertices, creases and vertex
// selection are unchanged; each triangle keeps its face's corner attributes,
// material and selection.
void triangulate_mesh(Mesh& mesh);

}  // namespace kiln
