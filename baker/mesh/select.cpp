#include "baker/mesh/select.h"

#include <cmath>

#include "baker/mesh/compact.h"
#include "baker/mesh/face_geometry.h"
#include "baker/texture/random.h"

namespace kiln {

std::vector<uint8_t> selected_vertex_mask(const Mesh& mesh) {
  if (mesh.vertex_selected.empty()) return std::vector<uint8_t>(mesh.vertex_count(), 0);
  return mesh.vertex_selected;
}

std::vector<uint8_t> selected_face_mask(const Mesh& mesh) {
  if (mesh.face_selected.empty()) return std::vector<uint8_t>(mesh.face_count(), 0);
  return mesh.face_selected;
}

bool has_selection(const Mesh& mesh) {
  for (uint8_t s : mesh.vertex_selected)
    if (s) return true;
  for (uint8_t s : mesh.face_selected)
    if (s) return true;
  return false;
}

std::vector<uint8_t> vertex_mask_for(const Mesh& mesh, bool only_selected) {
  return only_selected ? selected_vertex_mask(mesh) : std::vector<uint8_t>(mesh.vertex_count(), 1);
}

std::vector<uint8_t> face_mask_for(const Mesh& mesh, bool only_selected) {
  return only_selected ? selected_face_mask(mesh) : std::vector<uint8_t>(mesh.face_count(), 1);
}

void sync_selection_from_faces(Mesh& mesh) {
  mesh.face_selected = selected_face_mask(mesh);
  mesh.vertex_selected.assign(mesh.vertex_count(), 0);
  for (size_t f = 0; f < mesh.face_count(); ++f)
    if (mesh.face_selected[f])
      for (uint32_t c = mesh.face_begin[f]; c < mesh.face_begin[f + 1]; ++c)
        mesh.vertex_selected[mesh.corner_vertex[c]] = 1;
}

void sync_selection_from_vertices(Mesh& mesh) {
  mesh.vertex_selected = selected_vertex_mask(mesh);
  mesh.face_selected.assign(mesh.face_count(), 0);
  for (size_t f = 0; f < mesh.face_count(); ++f) {
    bool all = true;
    for (uint32_t c = mesh.face_begin[f]; c < mesh.face_begin[f + 1] && all; ++c)
      all = mesh.vertex_selected[mesh.corner_vertex[c]] != 0;
    mesh.face_selected[f] = all ? 1 : 0;
  }
}

void apply_selection(Mesh& mesh, SelectTarget target, const std::vector<uint8_t>& mask,
                     SelectCombine how) {
  const bool faces = target == SelectTarget::faces;
  std::vector<uint8_t> sel = faces ? selected_face_mask(mesh) : selected_vertex_mask(mesh);
  for (size_t i = 0; i < sel.size(); ++i) {
    const bool old = sel[i] != 0, add = mask[i] != 0;
    bool r = add;
    switch (how) {
      case SelectCombine::replace:
        r = add;
        break;
      case SelectCombine::add:
        r = old || add;
        break;
      case SelectCombine::subtract:
        r = old && !add;
        break;
      case SelectCombine::intersect:
        r = old && add;
        break;
    }
    sel[i] = r ? 1 : 0;
  }
  if (faces) {
    mesh.face_selected = std::move(sel);
    sync_selection_from_faces(mesh);
  } else {
    mesh.vertex_selected = std::move(sel);
    sync_selection_from_vertices(mesh);
  }
}

void clear_selection(Mesh& mesh) {
  mesh.face_selected.clear();
  mesh.vertex_selected.clear();
}

namespace {

bool in_box(glm::dvec3 p, glm::vec3 lo, glm::vec3 hi) {
  for (int k = 0; k < 3; ++k)
    if (!(p[k] >= double(lo[k]) && p[k] <= double(hi[k]))) return false;
  return true;
}

bool in_sphere(glm::dvec3 p, glm::vec3 center, float radius) {
  const glm::dvec3 d = p - glm::dvec3(center);
  return glm::dot(d, d) <= double(radius) * double(radius);
}

std::vector<uint8_t> faces_to_vertices(const Mesh& mesh, const std::vector<uint8_t>& faces) {
  std::vector<uint8_t> v(mesh.vertex_count(), 0);
  for (size_t f = 0; f < mesh.face_count(); ++f)
    if (faces[f])
      for (uint32_t c = mesh.face_begin[f]; c < mesh.face_begin[f + 1]; ++c)
        v[mesh.corner_vertex[c]] = 1;
  return v;
}

std::vector<uint8_t> complement(std::vector<uint8_t> m) {
  for (uint8_t& x : m) x = x ? 0 : 1;
  return m;
}

}  // namespace

std::vector<uint8_t> faces_in_box(const Mesh& mesh, glm::vec3 lo, glm::vec3 hi) {
  std::vector<uint8_t> m(mesh.face_count());
  for (size_t f = 0; f < m.size(); ++f) m[f] = in_box(face_centroid(mesh, f), lo, hi);
  return m;
}

std::vector<uint8_t> vertices_in_box(const Mesh& mesh, glm::vec3 lo, glm::vec3 hi) {
  std::vector<uint8_t> m(mesh.vertex_count());
  for (size_t v = 0; v < m.size(); ++v) m[v] = in_box(glm::dvec3(mesh.positions[v]), lo, hi);
  return m;
}

std::vector<uint8_t> faces_in_sphere(const Mesh& mesh, glm::vec3 center, float radius) {
  std::vector<uint8_t> m(mesh.face_count());
  for (size_t f = 0; f < m.size(); ++f) m[f] = in_sphere(face_centroid(mesh, f), center, radius);
  return m;
}

std::vector<uint8_t> vertices_in_sphere(const Mesh& mesh, glm::vec3 center, float radius) {
  std::vector<uint8_t> m(mesh.vertex_count());
  for (size_t v = 0; v < m.size(); ++v)
    m[v] = in_sphere(glm::dvec3(mesh.positions[v]), center, radius);
  return m;
}

std::vector<uint8_t> faces_by_normal(const Mesh& mesh, glm::vec3 direction, float degrees) {
  std::vector<uint8_t> m(mesh.face_count(), 0);
  const double len = glm::length(glm::dvec3(direction));
  if (!(len > 0.0)) return m;
  const glm::dvec3 d = glm::dvec3(direction) / len;
  // Compare cosines; a small slack keeps faces exactly at the limit (an angle
  // of 90 degrees to an axis-aligned side) selected despite rounding.
  const double limit = std::cos(double(degrees) * 3.14159265358979323846 / 180.0) - 1e-9;
  for (size_t f = 0; f < m.size(); ++f) {
    const glm::dvec3 a = face_area_vector(mesh, f);
    const double al = glm::length(a);
    m[f] = al > 0.0 && glm::dot(a / al, d) >= limit;
  }
  return m;
}

std::vector<uint8_t> vertices_by_normal(const Mesh& mesh, glm::vec3 direction, float degrees) {
  return faces_to_vertices(mesh, faces_by_normal(mesh, direction, degrees));
}

std::vector<uint8_t> random_mask(size_t count, uint64_t seed, double percentage) {
  std::vector<uint8_t> m(count);
  SplitMix rng{seed};
  const double p = percentage / 100.0;
  for (size_t i = 0; i < count; ++i) m[i] = rng.uniform() < p;
  return m;
}

std::vector<uint8_t> faces_by_material(const Mesh& mesh, uint32_t slot) {
  std::vector<uint8_t> m(mesh.face_count());
  for (size_t f = 0; f < m.size(); ++f) m[f] = mesh.face_material[f] == slot;
  return m;
}

std::vector<uint8_t> vertices_by_material(const Mesh& mesh, uint32_t slot) {
  return faces_to_vertices(mesh, faces_by_material(mesh, slot));
}

std::vector<uint8_t> grow_faces(const Mesh& mesh, const std::vector<uint8_t>& mask) {
  const std::vector<uint8_t> touched = faces_to_vertices(mesh, mask);
  std::vector<uint8_t> out(mesh.face_count(), 0);
  for (size_t f = 0; f < mesh.face_count(); ++f) {
    bool any = mask[f] != 0;
    for (uint32_t c = mesh.face_begin[f]; c < mesh.face_begin[f + 1] && !any; ++c)
      any = touched[mesh.corner_vertex[c]] != 0;
    out[f] = any;
  }
  return out;
}

std::vector<uint8_t> shrink_faces(const Mesh& mesh, const std::vector<uint8_t>& mask) {
  return complement(grow_faces(mesh, complement(mask)));
}

std::vector<uint8_t> grow_vertices(const Mesh& mesh, const std::vector<uint8_t>& mask) {
  std::vector<uint8_t> out = mask;
  for (size_t f = 0; f < mesh.face_count(); ++f) {
    const uint32_t b = mesh.face_begin[f], n = mesh.face_size(f);
    for (uint32_t i = 0; i < n; ++i) {
      const uint32_t a = mesh.corner_vertex[b + i], c = mesh.corner_vertex[b + (i + 1) % n];
      if (mask[a]) out[c] = 1;
      if (mask[c]) out[a] = 1;
    }
  }
  return out;
}

std::vector<uint8_t> shrink_vertices(const Mesh& mesh, const std::vector<uint8_t>& mask) {
  return complement(grow_vertices(mesh, complement(mask)));
}

size_t delete_faces(Mesh& mesh, const std::vector<uint8_t>& face_mask) {
  size_t selected = 0;
  for (uint8_t m : face_mask) selected += m != 0;
  if (selected == 0) return 0;
  const size_t before = mesh.face_count();
  compact_mesh(mesh, face_mask);
  clear_selection(mesh);
  return before - mesh.face_count();
}

}  // namespace kiln
