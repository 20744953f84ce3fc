#include "baker/mesh/weld.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numeric>

namespace kiln {
namespace {

// -0 and 0 are the same position.
glm::vec3 canonical(glm::vec3 p) {
  return p + glm::vec3(0.0f);
}

std::vector<uint32_t> exact_representatives(const Mesh& mesh) {
  const size_t nv = mesh.vertex_count();
  std::vector<uint32_t> order(nv);
  std::iota(order.begin(), order.end(), 0u);
  auto less = [&](uint32_t a, uint32_t b) {
    const glm::vec3 p = canonical(mesh.positions[a]), q = canonical(mesh.positions[b]);
    if (p.x != q.x) return p.x < q.x;
    if (p.y != q.y) return p.y < q.y;
    if (p.z != q.z) return p.z < q.z;
    return a < b;
  };
  std::sort(order.begin(), order.end(), less);
  std::vector<uint32_t> rep(nv);
  for (size_t i = 0; i < nv; ++i) {
    const bool same =
        i > 0 && canonical(mesh.positions[order[i - 1]]) == canonical(mesh.positions[order[i]]);
    rep[order[i]] = same ? rep[order[i - 1]] : order[i];
  }
  return rep;
}

// Grid cells of size epsilon: every vertex within epsilon of p lies in p's
// cell or one of its 26 neighbours. Vertices are sorted by (cell, index) and
// each looks up the neighbouring cells by binary search.
std::vector<uint32_t> grid_representatives(const Mesh& mesh, float epsilon) {
  const size_t nv = mesh.vertex_count();
  struct Cell {
    int64_t x, y, z;
    auto operator<=>(const Cell&) const = default;
  };
  std::vector<Cell> cell(nv);
  const double inv = 1.0 / double(epsilon);
  for (size_t v = 0; v < nv; ++v) {
    const glm::dvec3 p = glm::dvec3(mesh.positions[v]) * inv;
    // Clamped so that a tiny epsilon cannot overflow the cell index.
    auto axis = [](double x) { return int64_t(std::clamp(std::floor(x), -4e18, 4e18)); };
    cell[v] = Cell{axis(p.x), axis(p.y), axis(p.z)};
  }
  std::vector<uint32_t> order(nv);
  std::iota(order.begin(), order.end(), 0u);
  std::sort(order.begin(), order.end(),
            [&](uint32_t a, uint32_t b) { return cell[a] != cell[b] ? cell[a] < cell[b] : a < b; });
  const double eps2 = double(epsilon) * double(epsilon);
  std::vector<uint32_t> rep(nv, kInvalid);
  for (uint32_t v = 0; v < nv; ++v) {
    const glm::dvec3 p(mesh.positions[v]);
    uint32_t best = kInvalid;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const Cell c{cell[v].x + dx, cell[v].y + dy, cell[v].z + dz};
          auto it = std::lower_bound(order.begin(), order.end(), c,
                                     [&](uint32_t a, const Cell& k) { return cell[a] < k; });
          // Within a cell, candidates come in index order; only earlier ones count.
          for (; it != order.end() && cell[*it] == c && *it < v && *it < best; ++it) {
            if (rep[*it] != *it) continue;
            const glm::dvec3 d = glm::dvec3(mesh.positions[*it]) - p;
            if (glm::dot(d, d) <= eps2) best = *it;
          }
        }
    rep[v] = best == kInvalid ? v : best;
  }
  return rep;
}

}  // namespace

std::vector<uint32_t> weld_representatives(const Mesh& mesh, float epsilon) {
  return epsilon > 0.0f ? grid_representatives(mesh, epsilon) : exact_representatives(mesh);
}

IDRemap weld_by_position(Mesh& mesh, float epsilon) {
  const std::vector<uint32_t> rep = weld_representatives(mesh, epsilon);
  for (size_t v = 0; v < mesh.vertex_count(); ++v) {
    mesh.positions[v] = mesh.positions[rep[v]];
    if (!mesh.vertex_selected.empty() && mesh.vertex_selected[v]) mesh.vertex_selected[rep[v]] = 1;
  }
  for (uint32_t& v : mesh.corner_vertex) v = rep[v];

  // Creases: onto representatives, canonical order, highest weight per edge.
  std::vector<EdgeCrease> creases;
  for (EdgeCrease e : mesh.creases) {
    e.a = rep[e.a];
    e.b = rep[e.b];
    if (e.a == e.b) continue;
    if (e.a > e.b) std::swap(e.a, e.b);
    creases.push_back(e);
  }
  std::sort(creases.begin(), creases.end(), [](const EdgeCrease& x, const EdgeCrease& y) {
    if (x.a != y.a) return x.a < y.a;
    if (x.b != y.b) return x.b < y.b;
    return x.weight > y.weight;
  });
  creases.erase(std::unique(creases.begin(), creases.end(),
                            [](const EdgeCrease& x, const EdgeCrease& y) {
                              return x.a == y.a && x.b == y.b;
                            }),
                creases.end());
  mesh.creases = std::move(creases);

  // A corner on the same vertex as the one before it adds no edge.
  std::vector<uint8_t> drop_corners(mesh.corner_count(), 0);
  for (size_t f = 0; f < mesh.face_count(); ++f) {
    const uint32_t b = mesh.face_begin[f], e = mesh.face_begin[f + 1];
    uint32_t last = b;  // the last kept corner
    for (uint32_t c = b + 1; c < e; ++c) {
      if (mesh.corner_vertex[c] == mesh.corner_vertex[last])
        drop_corners[c] = 1;
      else
        last = c;
    }
    if (last != b && mesh.corner_vertex[last] == mesh.corner_vertex[b]) drop_corners[last] = 1;
  }
  IDRemap remap = compact_mesh(mesh, {}, drop_corners);
  for (size_t v = 0; v < rep.size(); ++v) remap.vertex[v] = remap.vertex[rep[v]];
  return remap;
}

}  // namespace kiln
