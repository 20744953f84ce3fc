#include "baker/mesh/extrude.h"

#include <algorithm>
#include <map>
#include <numeric>
#include <utility>

#include "baker/mesh/adjacency.h"
#include "baker/mesh/face_geometry.h"
#include "baker/mesh/select.h"

namespace kiln {
namespace {

uint32_t find_root(std::vector<uint32_t>& parent, uint32_t x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

// What moves with one region: an affine map per ring.
struct Region {
  glm::dvec3 area{0.0};
  glm::dvec3 weighted_centroid{0.0};
  glm::vec3 direction{0.0f};
  glm::vec3 centre{0.0f};
};

}  // namespace

size_t extrude_faces(Mesh& mesh, const std::vector<uint8_t>& face_mask, const ExtrudeOptions& o) {
  const size_t nf = mesh.face_count();
  const Adjacency adj = build_adjacency(mesh);
  const auto& corner_face = adj.corner_face;

  // A selected face's half-edge whose opposite is also selected joins the two
  // faces' regions; one without a selected opposite (an unselected
  // neighbour, an open or a non-manifold edge) is a region boundary.
  std::vector<uint32_t> parent(nf);
  std::iota(parent.begin(), parent.end(), 0u);
  std::vector<uint8_t> boundary(mesh.corner_count(), 0);
  bool any = false;
  for (uint32_t f = 0; f < nf; ++f) {
    if (!face_mask[f]) continue;
    any = true;
    for (uint32_t c = mesh.face_begin[f]; c < mesh.face_begin[f + 1]; ++c) {
      const uint32_t o = adj.opposite[c];
      if (o == kInvalid || !face_mask[corner_face[o]]) {
        boundary[c] = 1;
      } else if (o < c) {
        const uint32_t r1 = find_root(parent, f), r2 = find_root(parent, corner_face[o]);
        parent[std::max(r1, r2)] = std::min(r1, r2);
      }
    }
  }
  if (!any) return 0;
  // Region ids in order of their first face.
  std::vector<uint32_t> region_of(nf, UINT32_MAX);
  std::vector<Region> regions;
  for (uint32_t f = 0; f < nf; ++f) {
    if (!face_mask[f]) continue;
    const uint32_t root = find_root(parent, f);
    if (region_of[root] == UINT32_MAX) {
      region_of[root] = uint32_t(regions.size());
      regions.emplace_back();
    }
    region_of[f] = region_of[root];
    const glm::dvec3 a = face_area_vector(mesh, f);
    Region& r = regions[region_of[f]];
    r.area += a;
    r.weighted_centroid += glm::length(a) * face_centroid(mesh, f);
  }
  const bool along_normal = glm::length(o.direction) == 0.0f;
  for (Region& r : regions)
    r.direction = along_normal ? (glm::length(r.area) > 0.0 ? glm::vec3(glm::normalize(r.area))
                                                            : glm::vec3(0, 1, 0))
                               : glm::normalize(o.direction);
  // Area-weighted centre of each region (sum of |area| per region).
  {
    std::vector<double> weight(regions.size(), 0.0);
    for (uint32_t f = 0; f < nf; ++f)
      if (face_mask[f]) weight[region_of[f]] += glm::length(face_area_vector(mesh, f));
    for (size_t r = 0; r < regions.size(); ++r)
      regions[r].centre =
          weight[r] > 0.0 ? glm::vec3(regions[r].weighted_centroid / weight[r]) : glm::vec3(0.0f);
  }

  const int segments = std::clamp(o.segments, 1, kMaxExtrudeSegments);
  const bool has_inset = o.inset > 0.0f;
  const int rings = segments + (has_inset ? 1 : 0);
  auto ring_map = [&](const Region& r, int k, glm::vec3 p) {
    float dist = 0.0f, s = 1.0f;
    if (k > 0) {
      const int seg = has_inset ? k - 1 : k;  // steps along the extrusion
      const float t = float(seg) / float(segments);
      dist = o.distance * t;
      s = (1.0f - o.inset) * (1.0f + (o.scale - 1.0f) * t);
    }
    return r.centre + r.direction * dist + s * (p - r.centre);
  };

  // Boundary vertices of each region get `rings` new copies; the others move.
  std::map<std::pair<uint32_t, uint32_t>, uint32_t> ring_base;  // (vertex, region) -> first copy
  const std::vector<glm::vec3> original = mesh.positions;
  for (uint32_t c = 0; c < mesh.corner_count(); ++c) {
    if (!boundary[c]) continue;
    const uint32_t f = corner_face[c];
    for (uint32_t cc : {c, next_corner(mesh, adj, c)}) {
      const uint32_t v = mesh.corner_vertex[cc];
      auto [it, inserted] = ring_base.try_emplace({v, region_of[f]}, 0);
      if (!inserted) continue;
      it->second = uint32_t(mesh.positions.size());
      for (int k = 1; k <= rings; ++k)
        mesh.positions.push_back(ring_map(regions[region_of[f]], k, original[v]));
    }
  }
  const std::vector<uint32_t> old_corner_vertex = mesh.corner_vertex;
  std::vector<uint8_t> moved(original.size(), 0);
  for (uint32_t f = 0; f < nf; ++f) {
    if (!face_mask[f]) continue;
    for (uint32_t c = mesh.face_begin[f]; c < mesh.face_begin[f + 1]; ++c) {
      const uint32_t v = mesh.corner_vertex[c];
      auto it = ring_base.find({v, region_of[f]});
      if (it != ring_base.end()) {
        mesh.corner_vertex[c] = it->second + uint32_t(rings - 1);
      } else if (!moved[v]) {
        moved[v] = 1;
        mesh.positions[v] = ring_map(regions[region_of[f]], rings, original[v]);
      }
    }
  }

  // Walls: for cap half-edge u -> v, quads u_k, v_k, v_k+1, u_k+1 from the
  // old surface (ring 0) up to the cap, so both neighbours see opposite edges.
  const bool has_n = !mesh.corner_normal.empty(), has_t0 = !mesh.corner_uv0.empty();
  const bool has_t1 = !mesh.corner_uv1.empty(), has_col = !mesh.corner_color.empty();
  mesh.face_selected.resize(nf);
  for (uint32_t f = 0; f < nf; ++f) mesh.face_selected[f] = face_mask[f] ? 1 : 0;
  size_t walls = 0;
  for (uint32_t c = 0; c < boundary.size(); ++c) {
    if (!boundary[c]) continue;
    const uint32_t f = corner_face[c], cn = next_corner(mesh, adj, c);
    const uint32_t region = region_of[f];
    const uint32_t u0 = old_corner_vertex[c], v0 = old_corner_vertex[cn];
    const uint32_t ub = ring_base.at({u0, region}), vb = ring_base.at({v0, region});
    auto ring = [&](uint32_t v0_, uint32_t base, int k) {
      return k == 0 ? v0_ : base + uint32_t(k - 1);
    };
    for (int k = 0; k < rings; ++k) {
      const uint32_t q[4] = {ring(u0, ub, k), ring(v0, vb, k), ring(v0, vb, k + 1),
                             ring(u0, ub, k + 1)};
      for (uint32_t i = 0; i < 4; ++i) mesh.corner_vertex.push_back(q[i]);
      const uint32_t from_cap[4] = {c, cn, cn, c};
      for (uint32_t i = 0; i < 4; ++i) {
        if (has_t0) mesh.corner_uv0.push_back(mesh.corner_uv0[from_cap[i]]);
        if (has_t1) mesh.corner_uv1.push_back(mesh.corner_uv1[from_cap[i]]);
        if (has_col) mesh.corner_color.push_back(mesh.corner_color[from_cap[i]]);
      }
      mesh.face_begin.push_back(uint32_t(mesh.corner_vertex.size()));
      mesh.face_material.push_back(mesh.face_material[f]);
      mesh.face_selected.push_back(0);
      if (has_n) {
        const glm::vec3 n = face_normal(mesh, mesh.face_count() - 1);
        for (int i = 0; i < 4; ++i) mesh.corner_normal.push_back(n);
      }
      ++walls;
    }
  }
  mesh.corner_tangent.clear();
  mesh.vertex_selected.assign(mesh.vertex_count(), 0);
  sync_selection_from_faces(mesh);
  // Creases survive only on edges that still exist.
  if (!mesh.creases.empty()) {
    const Adjacency out = build_adjacency(mesh);
    std::vector<std::pair<uint32_t, uint32_t>> edges(out.edge_count());
    for (uint32_t e = 0; e < out.edge_count(); ++e)
      edge_vertices(mesh, out, e, edges[e].first, edges[e].second);
    // Sorted: adjacency numbers edges in (a, b) order.
    std::erase_if(mesh.creases, [&](const EdgeCrease& e) {
      return !std::binary_search(edges.begin(), edges.end(), std::pair{e.a, e.b});
    });
  }
  return walls;
}

}  // namespace kiln
