// Combining and placing whole meshes: merge, multiply, mirror, center.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "baker/mesh/mesh.h"

namespace kiln {

// Most corners merge and multiply may produce, whatever --max-faces says
// (Limits::max_faces is the ops' to check): corner and vertex indices are
// 32-bit, and staying below 2^31 leaves int conversions (OpenSubdiv) safe.
inline constexpr size_t kMaxCombinedCorners = size_t(1) << 31;

// All meshes in one, in order: vertices, faces and creases of mesh i follow
// those of mesh i - 1 (indices offset). An attribute present in some inputs
// only is filled elsewhere with a default: normals with the face normal,
// tangents (1, 0, 0, 1), UVs (0, 0), colours opaque white, selections 0.
// Material slots are kept as they are. The caller checks the size caps.
Mesh merge_meshes(const std::vector<const Mesh*>& meshes);

// `copies` copies of mesh, copy k transformed by step^k (copy 0 is the mesh
// itself), merged in order. copies >= 1; the caller checks the size caps.
Mesh multiply_mesh(const Mesh& mesh, int copies, const glm::mat4& step);

// Mirrors the mesh in the plane through the origin perpendicular to `axis`
// (0 = X, 1 = Y, 2 = Z): negates that coordinate of positions, normals and
// tangents, flips the tangents' bitangent sign and reverses the winding so
// faces stay front-facing. Exact: mirroring twice gives the mesh back.
void mirror_mesh(Mesh& mesh, int axis);

enum class CenterMode {
  bounds,   // the centre of the axis-aligned bounds
  centroid  // the mean of the vertex positions
};

// The point center_mesh moves to the origin (the origin for an empty mesh).
glm::dvec3 mesh_center(const Mesh& mesh, CenterMode mode);

// Translates the mesh so the axes flagged in `axes` of mesh_center are 0.
void center_mesh(Mesh& mesh, CenterMode mode, glm::bvec3 axes);

}  // namespace kiln
