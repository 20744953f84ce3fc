// Per-corner normals from the faces.
#pragma once

#include <vector>

#include <glm/glm.hpp>

#include "baker/mesh/adjacency.h"
#include "baker/mesh/mesh.h"

namespace kiln {

struct NormalOptions {
  // Corners around a vertex share a normal across each edge whose dihedral
  // angle (between the two face normals) is at most this, in degrees; 180
  // smooths every manifold edge, 0 only exactly coplanar faces.
  float smoothing_angle_degrees = 30.0f;
  // Edges with crease weight > 0 are always hard.
  bool split_creases = true;
};

// Per-corner normals: each corner gets the angle-weighted mean of the face
// normals of the corners around its vertex that it reaches without crossing a
// hard edge. Hard edges: boundary and non-manifold edges (nothing to cross),
// edges above the smoothing angle, creased edges when split_creases. Angle
// weighting (Thürmer and Wüthrich, as Blender and most viewers do) makes the
// result independent of how a surface is triangulated; area weighting would
// pull normals towards big faces. Faces without area contribute nothing. All
// corners of one smooth fan get bit-identical normals: each fan is summed in
// one fixed order from its canonical start (its clockwise-most corner, or its
// lowest corner when it closes), in float. Parallel over vertices, each
// vertex's fans summed once; independent of thread count.
std::vector<glm::vec3> smooth_corner_normals(const Mesh& mesh, const Adjacency& adj,
                                             const NormalOptions& options);

// The same into `out` (resized to the corner count), reusing its capacity.
void smooth_corner_normals(const Mesh& mesh, const Adjacency& adj, const NormalOptions& options,
                           std::vector<glm::vec3>& out);

// Every corner gets its face's normal (flat shading).
std::vector<glm::vec3> flat_corner_normals(const Mesh& mesh);

// Interior angle of the face at corner c, in radians (0 at a zero-length edge).
double corner_angle(const Mesh& mesh, const Adjacency& adj, uint32_t c);

// Unit mean of each vertex's corner normals (summed in corner order), or of
// its faces' area vectors when the mesh has no normals; zero for an unused
// vertex or one whose normals cancel.
std::vector<glm::vec3> vertex_normals(const Mesh& mesh);

}  // namespace kiln
