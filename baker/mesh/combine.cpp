#include "baker/mesh/combine.h"

#include <algorithm>

#include "baker/mesh/face_geometry.h"
#include "baker/mesh/transform.h"

namespace kiln {
namespace {

// Appends `src` (or `fill` values for count entries when src is absent) to
// dst, when any input has the attribute.
template <class T>
void append(std::vector<T>& dst, const std::vector<T>& src, size_t count, bool wanted,
            const T& fill) {
  if (!wanted) return;
  if (src.empty())
    dst.insert(dst.end(), count, fill);
  else
    dst.insert(dst.end(), src.begin(), src.end());
}

}  // namespace

Mesh merge_meshes(const std::vector<const Mesh*>& meshes) {
  if (meshes.size() == 1) return *meshes[0];
  bool normal = false, tangent = false, uv0 = false, uv1 = false, color = false, vsel = false,
       fsel = false;
  size_t nv = 0, nf = 0, nc = 0;
  for (const Mesh* m : meshes) {
    normal |= !m->corner_normal.empty();
    tangent |= !m->corner_tangent.empty();
    uv0 |= !m->corner_uv0.empty();
    uv1 |= !m->corner_uv1.empty();
    color |= !m->corner_color.empty();
    vsel |= !m->vertex_selected.empty();
    fsel |= !m->face_selected.empty();
    nv += m->vertex_count();
    nf += m->face_count();
    nc += m->corner_count();
  }
  Mesh out;
  out.positions.reserve(nv);
  out.corner_vertex.reserve(nc);
  out.face_begin.reserve(nf + 1);
  out.face_material.reserve(nf);
  for (const Mesh* m : meshes) {
    const uint32_t vbase = uint32_t(out.vertex_count()), cbase = uint32_t(out.corner_count());
    out.positions.insert(out.positions.end(), m->positions.begin(), m->positions.end());
    for (uint32_t v : m->corner_vertex) out.corner_vertex.push_back(v + vbase);
    for (size_t f = 1; f < m->face_begin.size(); ++f)
      out.face_begin.push_back(m->face_begin[f] + cbase);
    out.face_material.insert(out.face_material.end(), m->face_material.begin(),
                             m->face_material.end());
    if (normal && m->corner_normal.empty()) {
      for (size_t f = 0; f < m->face_count(); ++f)
        out.corner_normal.insert(out.corner_normal.end(), m->face_size(f), face_normal(*m, f));
    } else {
      append(out.corner_normal, m->corner_normal, 0, normal, glm::vec3(0.0f));
    }
    append(out.corner_tangent, m->corner_tangent, m->corner_count(), tangent,
           glm::vec4(1, 0, 0, 1));
    append(out.corner_uv0, m->corner_uv0, m->corner_count(), uv0, glm::vec2(0.0f));
    append(out.corner_uv1, m->corner_uv1, m->corner_count(), uv1, glm::vec2(0.0f));
    append(out.corner_color, m->corner_color, m->corner_count(), color, glm::vec4(1.0f));
    append(out.vertex_selected, m->vertex_selected, m->vertex_count(), vsel, uint8_t(0));
    append(out.face_selected, m->face_selected, m->face_count(), fsel, uint8_t(0));
    // Offsets grow with the input index, so the creases stay sorted.
    for (const EdgeCrease& e : m->creases)
      out.creases.push_back({e.a + vbase, e.b + vbase, e.weight});
  }
  return out;
}

Mesh multiply_mesh(const Mesh& mesh, int copies, const glm::mat4& step) {
  std::vector<Mesh> parts(size_t(std::max(copies, 1)), mesh);
  glm::mat4 m(1.0f);
  for (size_t k = 1; k < parts.size(); ++k) {
    m = step * m;
    transform_mesh(parts[k], m);
  }
  std::vector<const Mesh*> ptrs;
  for (const Mesh& p : parts) ptrs.push_back(&p);
  return merge_meshes(ptrs);
}

void mirror_mesh(Mesh& mesh, int axis) {
  for (glm::vec3& p : mesh.positions) p[axis] = -p[axis];
  for (glm::vec3& n : mesh.corner_normal) n[axis] = -n[axis];
  for (glm::vec4& t : mesh.corner_tangent) {
    t[axis] = -t[axis];
    t.w = -t.w;
  }
  reverse_winding(mesh);
}

glm::dvec3 mesh_center(const Mesh& mesh, CenterMode mode) {
  if (mesh.positions.empty()) return glm::dvec3(0.0);
  if (mode == CenterMode::centroid) {
    glm::dvec3 sum(0.0);
    for (const glm::vec3& p : mesh.positions) sum += glm::dvec3(p);
    return sum / double(mesh.vertex_count());
  }
  glm::vec3 lo = mesh.positions[0], hi = mesh.positions[0];
  for (const glm::vec3& p : mesh.positions) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  return 0.5 * (glm::dvec3(lo) + glm::dvec3(hi));
}

void center_mesh(Mesh& mesh, CenterMode mode, glm::bvec3 axes) {
  const glm::dvec3 c = mesh_center(mesh, mode);
  for (glm::vec3& p : mesh.positions)
    for (int k = 0; k < 3; ++k)
      if (axes[k]) p[k] = float(double(p[k]) - c[k]);
}

}  // namespace kiln
