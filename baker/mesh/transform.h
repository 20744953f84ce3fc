// Affine transforms of meshes.
#pragma once

#include <glm/glm.hpp>

#include "baker/mesh/mesh.h"

namespace kiln {

// M = T * Rz * Ry * Rx * S for column vectors: scale, then rotate about X, Y
// and Z in that order (angles in degrees), then translate.
glm::mat4 trs_matrix(glm::vec3 scale, glm::vec3 rotate_degrees, glm::vec3 translate);

// Transforms positions by m and normals by the inverse transpose of its linear
// part, renormalised. A mirroring m (negative determinant) also reverses the
// winding so faces stay front-facing. m's linear part must be invertible.
void transform_mesh(Mesh& mesh, const glm::mat4& m);

// Reverses the corner order of every face, with its normals and UVs: front
// faces become back faces and vice versa.
void reverse_winding(Mesh& mesh);

}  // namespace kiln
