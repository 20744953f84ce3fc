#include "baker/mesh/triangulate.h"

#include <cmath>

#include "baker/mesh/face_geometry.h"

namespace kiln {
namespace {

double cross2(glm::dvec2 a, glm::dvec2 b) {
  return a.x * b.y - a.y * b.x;
}

// Twice the signed area of triangle abc; positive when counter-clockwise.
double orient(glm::dvec2 a, glm::dvec2 b, glm::dvec2 c) {
  return cross2(b - a, c - a);
}

bool inside_triangle(glm::dvec2 p, glm::dvec2 a, glm::dvec2 b, glm::dvec2 c) {
  // Inclusive: a point on an edge also blocks the ear, so ears never cut
  // through a vertex lying on their diagonal.
  return orient(a, b, p) >= 0.0 && orient(b, c, p) >= 0.0 && orient(c, a, p) >= 0.0;
}

}  // namespace

std::vector<uint32_t> triangulate_face(const Mesh& mesh, size_t f) {
  const uint32_t n = mesh.face_size(f), begin = mesh.face_begin[f];
  std::vector<uint32_t> tris;
  tris.reserve(size_t(n - 2) * 3);
  if (n == 3) return {0, 1, 2};

  // A right-handed basis (u, v, normal), so counter-clockwise stays positive.
  glm::dvec3 normal = face_area_vector(mesh, f);
  const double len = glm::length(normal);
  normal = len > 0.0 ? normal / len : glm::dvec3(0, 0, 1);
  const glm::dvec3 helper = std::abs(normal.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
  const glm::dvec3 u = glm::normalize(glm::cross(helper, normal));
  const glm::dvec3 v = glm::cross(normal, u);
  const glm::dvec3 origin(mesh.positions[mesh.corner_vertex[begin]]);
  std::vector<glm::dvec2> p(n);
  for (uint32_t i = 0; i < n; ++i) {
    const glm::dvec3 d = glm::dvec3(mesh.positions[mesh.corner_vertex[begin + i]]) - origin;
    p[i] = {glm::dot(d, u), glm::dot(d, v)};
  }

  bool convex = true;
  for (uint32_t i = 0; i < n && convex; ++i)
    convex = orient(p[(i + n - 1) % n], p[i], p[(i + 1) % n]) >= 0.0;
  if (convex) {
    for (uint32_t i = 1; i + 1 < n; ++i) tris.insert(tris.end(), {0, i, i + 1});
    return tris;
  }

  std::vector<uint32_t> ring(n);
  for (uint32_t i = 0; i < n; ++i) ring[i] = i;
  while (ring.size() > 3) {
    const size_t m = ring.size();
    size_t ear = m, most_convex = 0;
    double best = -INFINITY;
    for (size_t i = 0; i < m && ear == m; ++i) {
      const uint32_t a = ring[(i + m - 1) % m], b = ring[i], c = ring[(i + 1) % m];
      const double o = orient(p[a], p[b], p[c]);
      if (o > best) best = o, most_convex = i;
      if (!(o > 0.0)) continue;
      bool blocked = false;
      for (size_t j = 0; j < m && !blocked; ++j) {
        const uint32_t q = ring[j];
        if (q == a || q == b || q == c || p[q] == p[a] || p[q] == p[b] || p[q] == p[c]) continue;
        blocked = inside_triangle(p[q], p[a], p[b], p[c]);
      }
      if (!blocked) ear = i;
    }
    if (ear == m) ear = most_convex;
    tris.insert(tris.end(), {ring[(ear + m - 1) % m], ring[ear], ring[(ear + 1) % m]});
    ring.erase(ring.begin() + ptrdiff_t(ear));
  }
  tris.insert(tris.end(), {ring[0], ring[1], ring[2]});
  return tris;
}

namespace {

template <class T>
void gather(std::vector<T>& v, const std::vector<uint32_t>& source) {
  if (v.empty()) return;
  std::vector<T> out(source.size());
  for (size_t i = 0; i < source.size(); ++i) out[i] = v[source[i]];
  v = std::move(out);
}

}  // namespace

void triangulate_mesh(Mesh& mesh) {
  bool any = false;
  for (size_t f = 0; f < mesh.face_count() && !any; ++f) any = mesh.face_size(f) > 3;
  if (!any) return;

  std::vector<uint32_t> source;  // new corner -> old corner
  std::vector<uint32_t> material;
  std::vector<uint8_t> selected;
  const bool has_sel = !mesh.face_selected.empty();
  for (size_t f = 0; f < mesh.face_count(); ++f) {
    const std::vector<uint32_t> tris = triangulate_face(mesh, f);
    for (uint32_t i : tris) source.push_back(mesh.face_begin[f] + i);
    for (size_t t = 0; t < tris.size() / 3; ++t) {
      material.push_back(mesh.face_material[f]);
      if (has_sel) selected.push_back(mesh.face_selected[f]);
    }
  }
  gather(mesh.corner_vertex, source);
  gather(mesh.corner_normal, source);
  gather(mesh.corner_tangent, source);
  gather(mesh.corner_uv0, source);
  gather(mesh.corner_uv1, source);
  gather(mesh.corner_color, source);
  mesh.face_begin.resize(material.size() + 1);
  for (size_t f = 0; f <= material.size(); ++f) mesh.face_begin[f] = uint32_t(3 * f);
  mesh.face_material = std::move(material);
  mesh.face_selected = std::move(selected);
}

}  // namespace kiln
