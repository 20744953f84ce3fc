// The `shadow` mesh-preparation program: the input of a GPU shadow volume
// (silhouette extrusion and caps) for a closed 2-manifold caster.
#pragma once

#include <vector>

#include "baker/mesh/mesh.h"
#include "packer/geobuffer.h"
#include "packer/programs.h"

namespace kiln {

// One GeoBuffer for the whole mesh (material 0), or none for a mesh without
// faces. With n mesh vertices: 2n vertices, position as Float32x4, vertex i
// = (positions[i], 1) and vertex n + i = (positions[i], 0) (the copy a shader
// pushes to infinity). Own triangle indices: every face triangulated
// (triangulate_face), referencing vertices 0..n-1 only (the light cap; the
// dark cap is the same triangles offset by n, reversed); 16-bit indices when
// 2n <= 65535, else 32-bit. Streams, in this order:
// - "planes": one Float32x4 `plane` per original face (a triangulated face
//   keeps one plane): unit normal xyz and d with dot(normal, p) + d = 0.
// - "edges": one Uint32x4 `edge` record per edge, in adjacency edge order:
//   v0 < v1, f0 the face in which the edge runs v0 -> v1, f1 the other face.
// Bounds cover the mesh's positions. Throws std::runtime_error on an
// inconsistent mesh, and on a mesh that is not closed or not manifold, naming
// the number of open and non-manifold edges and the first of each (vertices
// and positions).
std::vector<GeoBuffer> build_shadow(const Mesh& mesh, const ProgramOptions& options);

}  // namespace kiln
