// Affine transforms of meshes.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "baker/mesh/mesh.h"

namespace kiln {

// M = T * Rz * Ry * Rx * S for column vectors: scale, then rotate about X, Y
// and Z in that order (angles in degrees), then translate.
glm::mat4 trs_matrix(glm::vec3 scale, glm::vec3 rotate_degrees, glm::vec3 translate);

// Transforms positions by m and normals by the inverse transpose of its linear
// part, renormalised; tangents by the linear part, a mirror flipping their
// bitangent sign. A mirroring m (negative determinant) also reverses the
// winding so faces stay front-facing. m's linear part must be invertible.
void transform_mesh(Mesh& mesh, const glm::mat4& m);

// Transforms only the vertices whose `vertex_mask` entry is non-zero (one per
// vertex), and the normals and tangents of the corners on them; the winding is
// kept even when m mirrors, since a partial mirror has no consistent flip.
void transform_vertices(Mesh& mesh, const glm::mat4& m, const std::vector<uint8_t>& vertex_mask);

// Reverses the corner order of every face with all its corner attributes:
// front faces become back faces and vice versa. Normals are left as they are.
void reverse_winding(Mesh& mesh);

// Reverses the corner order of the faces whose `face_mask` entry is non-zero
// (one per face), with their corner attributes.
void reverse_winding(Mesh& mesh, const std::vector<uint8_t>& face_mask);

// Turns the masked faces (all faces when face_mask is empty) inside out:
// reverses their winding and negates their corner normals, and flips the
// tangents' bitangent sign so the tangent frame stays right-handed.
void flip_faces(Mesh& mesh, const std::vector<uint8_t>& face_mask);

}  // namespace kiln
