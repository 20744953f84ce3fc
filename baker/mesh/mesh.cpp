#include "baker/mesh/mesh.h"

#include <string>

namespace kiln {

uint32_t Mesh::add_face(std::initializer_list<uint32_t> verts,
                        std::initializer_list<glm::vec3> normals,
                        std::initializer_list<glm::vec2> uvs, uint32_t material) {
  for (uint32_t v : verts) corner_vertex.push_back(v);
  for (const glm::vec3& n : normals) corner_normal.push_back(n);
  for (const glm::vec2& t : uvs) corner_uv0.push_back(t);
  face_begin.push_back(uint32_t(corner_vertex.size()));
  face_material.push_back(material);
  return uint32_t(face_count() - 1);
}

size_t Mesh::bytes() const {
  return positions.size() * sizeof(glm::vec3) + face_begin.size() * sizeof(uint32_t) +
         corner_vertex.size() * sizeof(uint32_t) + corner_normal.size() * sizeof(glm::vec3) +
         corner_uv0.size() * sizeof(glm::vec2) + face_material.size() * sizeof(uint32_t);
}

std::string mesh_consistency_error(const Mesh& m) {
  if (m.face_begin.empty() || m.face_begin.front() != 0) return "face_begin must start with 0";
  if (m.face_begin.back() != m.corner_vertex.size())
    return "face_begin does not end at corner count";
  for (size_t f = 0; f < m.face_count(); ++f)
    if (m.face_begin[f + 1] < m.face_begin[f] + 3)
      return "face " + std::to_string(f) + " has fewer than 3 corners";
  for (uint32_t v : m.corner_vertex)
    if (v >= m.positions.size())
      return "corner refers to vertex " + std::to_string(v) + " out of range";
  if (!m.corner_normal.empty() && m.corner_normal.size() != m.corner_count())
    return "corner_normal size differs from corner count";
  if (!m.corner_uv0.empty() && m.corner_uv0.size() != m.corner_count())
    return "corner_uv0 size differs from corner count";
  if (m.face_material.size() != m.face_count()) return "face_material size differs from face count";
  return {};
}

}  // namespace kiln
