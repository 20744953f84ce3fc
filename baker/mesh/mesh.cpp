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

namespace {

template <class T>
size_t array_bytes(const std::vector<T>& v) {
  return v.size() * sizeof(T);
}

template <class T>
bool sized(const std::vector<T>& v, size_t n) {
  return v.empty() || v.size() == n;
}

}  // namespace

size_t Mesh::bytes() const {
  return array_bytes(positions) + array_bytes(vertex_selected) + array_bytes(face_begin) +
         array_bytes(corner_vertex) + array_bytes(corner_normal) + array_bytes(corner_tangent) +
         array_bytes(corner_uv0) + array_bytes(corner_uv1) + array_bytes(corner_color) +
         array_bytes(face_material) + array_bytes(face_selected) + array_bytes(creases);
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
  const size_t nc = m.corner_count();
  if (!sized(m.corner_normal, nc)) return "corner_normal size differs from corner count";
  if (!sized(m.corner_tangent, nc)) return "corner_tangent size differs from corner count";
  if (!sized(m.corner_uv0, nc)) return "corner_uv0 size differs from corner count";
  if (!sized(m.corner_uv1, nc)) return "corner_uv1 size differs from corner count";
  if (!sized(m.corner_color, nc)) return "corner_color size differs from corner count";
  if (!sized(m.vertex_selected, m.vertex_count()))
    return "vertex_selected size differs from vertex count";
  if (m.face_material.size() != m.face_count()) return "face_material size differs from face count";
  if (!sized(m.face_selected, m.face_count())) return "face_selected size differs from face count";
  for (size_t i = 0; i < m.creases.size(); ++i) {
    const EdgeCrease& e = m.creases[i];
    if (e.a >= e.b || e.b >= m.positions.size())
      return "crease " + std::to_string(i) + " is not an edge a < b of existing vertices";
    if (i > 0 &&
        (m.creases[i - 1].a > e.a || (m.creases[i - 1].a == e.a && m.creases[i - 1].b >= e.b)))
      return "creases are not sorted and unique";
  }
  return {};
}

}  // namespace kiln
