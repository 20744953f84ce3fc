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

namespace {

// A zero vector stays zero rather than becoming NaN.
glm::vec3 normalized_or_zero(glm::vec3 v) {
  const float len = glm::length(v);
  return len > 0.0f ? v / len : v;
}

// A mirror turns the tangent frame left-handed, so the bitangent sign flips.
void transform_corner(Mesh& mesh, size_t c, const glm::mat3& linear, const glm::mat3& normal_m,
                      bool mirror) {
  if (!mesh.corner_normal.empty())
    mesh.corner_normal[c] = normalized_or_zero(normal_m * mesh.corner_normal[c]);
  if (!mesh.corner_tangent.empty()) {
    glm::vec4& t = mesh.corner_tangent[c];
    t = glm::vec4(normalized_or_zero(linear * glm::vec3(t)), mirror ? -t.w : t.w);
  }
}

template <class T>
void reverse_range(std::vector<T>& v, size_t b, size_t e) {
  if (!v.empty()) std::reverse(v.begin() + b, v.begin() + e);
}

void reverse_face(Mesh& mesh, size_t f) {
  const size_t b = mesh.face_begin[f], e = mesh.face_begin[f + 1];
  reverse_range(mesh.corner_vertex, b, e);
  reverse_range(mesh.corner_normal, b, e);
  reverse_range(mesh.corner_tangent, b, e);
  reverse_range(mesh.corner_uv0, b, e);
  reverse_range(mesh.corner_uv1, b, e);
  reverse_range(mesh.corner_color, b, e);
}

}  // namespace

void transform_mesh(Mesh& mesh, const glm::mat4& m) {
  for (glm::vec3& p : mesh.positions) p = glm::vec3(m * glm::vec4(p, 1.0f));
  const glm::mat3 linear(m);
  const glm::mat3 normal_matrix = glm::transpose(glm::inverse(linear));
  const bool mirror = glm::determinant(linear) < 0.0f;
  for (size_t c = 0; c < mesh.corner_count(); ++c)
    transform_corner(mesh, c, linear, normal_matrix, mirror);
  if (mirror) reverse_winding(mesh);
}

void transform_vertices(Mesh& mesh, const glm::mat4& m, const std::vector<uint8_t>& vertex_mask) {
  for (size_t v = 0; v < mesh.vertex_count(); ++v)
    if (vertex_mask[v]) mesh.positions[v] = glm::vec3(m * glm::vec4(mesh.positions[v], 1.0f));
  const glm::mat3 linear(m);
  const glm::mat3 normal_matrix = glm::transpose(glm::inverse(linear));
  const bool mirror = glm::determinant(linear) < 0.0f;
  for (size_t c = 0; c < mesh.corner_count(); ++c)
    if (vertex_mask[mesh.corner_vertex[c]])
      transform_corner(mesh, c, linear, normal_matrix, mirror);
}

void reverse_winding(Mesh& mesh) {
  for (size_t f = 0; f < mesh.face_count(); ++f) reverse_face(mesh, f);
}

void reverse_winding(Mesh& mesh, const std::vector<uint8_t>& face_mask) {
  for (size_t f = 0; f < mesh.face_count(); ++f)
    if (face_mask[f]) reverse_face(mesh, f);
}

void flip_faces(Mesh& mesh, const std::vector<uint8_t>& face_mask) {
  for (size_t f = 0; f < mesh.face_count(); ++f) {
    if (!face_mask.empty() && !face_mask[f]) continue;
    reverse_face(mesh, f);
    for (size_t c = mesh.face_begin[f]; c < mesh.face_begin[f + 1]; ++c) {
      if (!mesh.corner_normal.empty()) mesh.corner_normal[c] = -mesh.corner_normal[c];
      if (!mesh.corner_tangent.empty()) mesh.corner_tangent[c].w = -mesh.corner_tangent[c].w;
    }
  }
}

}  // namespace kiln
