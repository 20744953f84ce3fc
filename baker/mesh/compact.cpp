#include "baker/mesh/compact.h"

#include "baker/mesh/validate.h"

namespace kiln {
namespace {

// Keeps the entries of an attribute array whose remap is valid (absent arrays
// stay absent). The remap is monotonic, so this compacts in place.
template <class T>
void keep(std::vector<T>& values, const std::vector<uint32_t>& remap) {
  if (values.empty()) return;
  for (size_t i = 0; i < remap.size(); ++i)
    if (remap[i] != kInvalid) values[remap[i]] = values[i];
  size_t kept = 0;
  for (uint32_t r : remap) kept += r != kInvalid;
  values.resize(kept);
}

}  // namespace

IDRemap compact_mesh(Mesh& mesh, std::span<const uint8_t> drop_faces,
                     std::span<const uint8_t> drop_corners) {
  const size_t nf = mesh.face_count(), nc = mesh.corner_count();
  IDRemap remap;

  // Corners first: a face must be judged on the corners it keeps.
  remap.corner.assign(nc, kInvalid);
  std::vector<uint32_t> begin(nf + 1, 0);
  uint32_t next = 0;
  for (size_t f = 0; f < nf; ++f) {
    begin[f] = next;
    for (uint32_t c = mesh.face_begin[f]; c < mesh.face_begin[f + 1]; ++c)
      if (drop_corners.empty() || !drop_corners[c]) remap.corner[c] = next++;
  }
  begin[nf] = next;
  if (next != nc) {
    keep(mesh.corner_vertex, remap.corner);
    keep(mesh.corner_normal, remap.corner);
    keep(mesh.corner_tangent, remap.corner);
    keep(mesh.corner_uv0, remap.corner);
    keep(mesh.corner_uv1, remap.corner);
    keep(mesh.corner_color, remap.corner);
    mesh.face_begin = begin;
  }

  // Faces: drop flagged, short and degenerate ones, with their corners.
  remap.face.assign(nf, kInvalid);
  std::vector<uint32_t> corner_keep(mesh.corner_count(), kInvalid);
  uint32_t faces = 0, corners = 0;
  for (size_t f = 0; f < nf; ++f) {
    const bool drop = (!drop_faces.empty() && drop_faces[f]) || mesh.face_size(f) < 3 ||
                      is_degenerate_face(mesh, f);
    if (drop) continue;
    remap.face[f] = faces++;
    for (uint32_t c = mesh.face_begin[f]; c < mesh.face_begin[f + 1]; ++c)
      corner_keep[c] = corners++;
  }
  if (faces != nf) {
    std::vector<uint32_t> fb{0};
    fb.reserve(faces + 1);
    for (size_t f = 0; f < nf; ++f)
      if (remap.face[f] != kInvalid) fb.push_back(fb.back() + mesh.face_size(f));
    keep(mesh.corner_vertex, corner_keep);
    keep(mesh.corner_normal, corner_keep);
    keep(mesh.corner_tangent, corner_keep);
    keep(mesh.corner_uv0, corner_keep);
    keep(mesh.corner_uv1, corner_keep);
    keep(mesh.corner_color, corner_keep);
    keep(mesh.face_material, remap.face);
    keep(mesh.face_selected, remap.face);
    mesh.face_begin = std::move(fb);
    for (uint32_t& r : remap.corner)
      if (r != kInvalid) r = corner_keep[r];
  }

  // Vertices: drop those no face uses.
  const size_t nv = mesh.vertex_count();
  remap.vertex.assign(nv, kInvalid);
  for (uint32_t v : mesh.corner_vertex) remap.vertex[v] = 0;
  uint32_t verts = 0;
  for (size_t v = 0; v < nv; ++v)
    if (remap.vertex[v] != kInvalid) remap.vertex[v] = verts++;
  if (verts != nv) {
    keep(mesh.positions, remap.vertex);
    keep(mesh.vertex_selected, remap.vertex);
    for (uint32_t& v : mesh.corner_vertex) v = remap.vertex[v];
    // The vertex remap is monotonic, so creases stay sorted with a < b.
    size_t k = 0;
    for (const EdgeCrease& e : mesh.creases) {
      if (remap.vertex[e.a] == kInvalid || remap.vertex[e.b] == kInvalid) continue;
      mesh.creases[k++] = EdgeCrease{remap.vertex[e.a], remap.vertex[e.b], e.weight};
    }
    mesh.creases.resize(k);
  }
  return remap;
}

}  // namespace kiln
