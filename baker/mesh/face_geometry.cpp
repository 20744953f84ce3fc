#include "baker/mesh/face_geometry.h"

#include <cmath>

namespace kiln {

glm::dvec3 face_area_vector(const Mesh& mesh, size_t f) {
  const uint32_t begin = mesh.face_begin[f];
  const uint32_t end = mesh.face_begin[f + 1];
  const glm::dvec3 origin(mesh.positions[mesh.corner_vertex[begin]]);
  glm::dvec3 n(0.0);
  for (uint32_t c = begin; c < end; ++c) {
    glm::dvec3 a = glm::dvec3(mesh.positions[mesh.corner_vertex[c]]) - origin;
    glm::dvec3 b =
        glm::dvec3(mesh.positions[mesh.corner_vertex[c + 1 < end ? c + 1 : begin]]) - origin;
    n += glm::cross(a, b);
  }
  return 0.5 * n;
}

glm::vec3 face_normal(const Mesh& mesh, size_t f) {
  glm::dvec3 n = face_area_vector(mesh, f);
  double len = glm::length(n);
  if (!(len > 0.0) || !std::isfinite(len)) return glm::vec3(0.0f, 0.0f, 1.0f);
  return glm::vec3(n / len);
}

glm::dvec3 face_centroid(const Mesh& mesh, size_t f) {
  glm::dvec3 c(0.0);
  for (uint32_t i = mesh.face_begin[f]; i < mesh.face_begin[f + 1]; ++i)
    c += glm::dvec3(mesh.positions[mesh.corner_vertex[i]]);
  return c / double(mesh.face_size(f));
}

}  // namespace kiln
