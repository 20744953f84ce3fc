#include "baker/mesh/transform.h"

#include <algorithm>

#include <glm/gtc/matrix_transform.hpp>

namespace kiln {

glm::mat4 trs_matrix(glm::vec3 scale, glm::vec3 rotate_degrees, glm::vec3 translate) {
  const glm::mat4 id(1.0f);
  const glm::vec3 r = glm::radians(rotate_degrees);
  const glm::mat4 rx = glm::rotate(id, r.x, glm::vec3(1, 0, 0));
  const glm::mat4 ry = glm::rotate(id, r.y, glm::vec3(0, 1, 0));
  const glm::mat4 rz = glm::rotate(id, r.z, glm::vec3(0, 0, 1));
  return glm::translate(id, translate) * rz * ry * rx * glm::scale(id, scale);
}

void transform_mesh(Mesh& mesh, const glm::mat4& m) {
  for (glm::vec3& p : mesh.positions) p = glm::vec3(m * glm::vec4(p, 1.0f));
  const glm::mat3 linear(m);
  const glm::mat3 normal_matrix = glm::transpose(glm::inverse(linear));
  for (glm::vec3& n : mesh.corner_normal) {
    const glm::vec3 t = normal_matrix * n;
    const float len = glm::length(t);
    // A zero normal stays zero rather than becoming NaN.
    if (len > 0.0f) n = t / len;
  }
  if (glm::determinant(linear) < 0.0f) reverse_winding(mesh);
}

void reverse_winding(Mesh& mesh) {
  const bool normals = !mesh.corner_normal.empty();
  const bool uvs = !mesh.corner_uv0.empty();
  for (size_t f = 0; f < mesh.face_count(); ++f) {
    const size_t b = mesh.face_begin[f], e = mesh.face_begin[f + 1];
    std::reverse(mesh.corner_vertex.begin() + b, mesh.corner_vertex.begin() + e);
    if (normals) std::reverse(mesh.corner_normal.begin() + b, mesh.corner_normal.begin() + e);
    if (uvs) std::reverse(mesh.corner_uv0.begin() + b, mesh.corner_uv0.begin() + e);
  }
}

}  // namespace kiln
