#include "baker/mesh/smooth.h"

#include <algorithm>
#include <utility>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace kiln {
namespace {

// Vertex neighbours in compressed rows: neighbours of v are
// adj[begin[v] .. begin[v + 1]), sorted, each once.
struct Neighbours {
  std::vector<uint32_t> begin;
  std::vector<uint32_t> adj;
  std::vector<uint8_t> boundary;  // per vertex: on an edge used by one face
};

Neighbours build_neighbours(const Mesh& mesh, bool boundary_only_for_boundary) {
  // Every undirected edge with its use count.
  std::vector<std::pair<uint32_t, uint32_t>> h;
  h.reserve(mesh.corner_count());
  for (size_t f = 0; f < mesh.face_count(); ++f) {
    const uint32_t b = mesh.face_begin[f], n = mesh.face_size(f);
    for (uint32_t i = 0; i < n; ++i) {
      const uint32_t u = mesh.corner_vertex[b + i], v = mesh.corner_vertex[b + (i + 1) % n];
      h.push_back({std::min(u, v), std::max(u, v)});
    }
  }
  std::sort(h.begin(), h.end());
  struct Edge {
    uint32_t a, b;
    bool boundary;
  };
  std::vector<Edge> edges;
  for (size_t i = 0; i < h.size();) {
    size_t j = i + 1;
    while (j < h.size() && h[j] == h[i]) ++j;
    edges.push_back({h[i].first, h[i].second, j - i == 1});
    i = j;
  }
  const size_t nv = mesh.vertex_count();
  Neighbours nb;
  nb.boundary.assign(nv, 0);
  for (const Edge& e : edges)
    if (e.boundary) nb.boundary[e.a] = nb.boundary[e.b] = 1;
  // A boundary vertex only counts its boundary edges when it slides along
  // the boundary.
  auto counts = [&](const Edge& e, uint32_t v) {
    return !boundary_only_for_boundary || !nb.boundary[v] || e.boundary;
  };
  nb.begin.assign(nv + 1, 0);
  for (const Edge& e : edges) {
    if (counts(e, e.a)) ++nb.begin[e.a + 1];
    if (counts(e, e.b)) ++nb.begin[e.b + 1];
  }
  for (size_t v = 0; v < nv; ++v) nb.begin[v + 1] += nb.begin[v];
  nb.adj.resize(nb.begin[nv]);
  std::vector<uint32_t> fill(nb.begin.begin(), nb.begin.end() - 1);
  for (const Edge& e : edges) {
    if (counts(e, e.a)) nb.adj[fill[e.a]++] = e.b;
    if (counts(e, e.b)) nb.adj[fill[e.b]++] = e.a;
  }
  for (size_t v = 0; v < nv; ++v)
    std::sort(nb.adj.begin() + nb.begin[v], nb.adj.begin() + nb.begin[v + 1]);
  return nb;
}

// One Jacobi step of factor `step` from src into dst.
void laplacian_step(const Neighbours& nb, const std::vector<uint8_t>& moves, float step,
                    const std::vector<glm::vec3>& src, std::vector<glm::vec3>& dst) {
  const size_t nv = src.size();
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, nv, 2048),
      [&](const tbb::blocked_range<size_t>& r) {
        for (size_t v = r.begin(); v != r.end(); ++v) {
          const uint32_t b = nb.begin[v], e = nb.begin[v + 1];
          if (!moves[v] || b == e) {
            dst[v] = src[v];
            continue;
          }
          glm::vec3 sum(0.0f);
          for (uint32_t i = b; i < e; ++i) sum += src[nb.adj[i]];
          const glm::vec3 mean = sum / float(e - b);
          dst[v] = src[v] + step * (mean - src[v]);
        }
      },
      tbb::static_partitioner());
}

}  // namespace

void smooth_positions(Mesh& mesh, const SmoothOptions& o, const std::vector<uint8_t>& mask) {
  if (o.iterations <= 0 || mesh.vertex_count() == 0) return;
  const Neighbours nb = build_neighbours(mesh, !o.fix_boundary);
  std::vector<uint8_t> moves(mesh.vertex_count(), 1);
  for (size_t v = 0; v < moves.size(); ++v) {
    if (!mask.empty() && !mask[v]) moves[v] = 0;
    if (o.fix_boundary && nb.boundary[v]) moves[v] = 0;
  }
  std::vector<glm::vec3> tmp(mesh.vertex_count());
  for (int it = 0; it < std::min(o.iterations, kMaxSmoothIterations); ++it) {
    laplacian_step(nb, moves, o.lambda, mesh.positions, tmp);
    std::swap(tmp, mesh.positions);
    if (o.mu != 0.0f) {
      laplacian_step(nb, moves, o.mu, mesh.positions, tmp);
      std::swap(tmp, mesh.positions);
    }
  }
  if (!mesh.corner_normal.empty()) smooth_corner_normals(mesh);
}

void smooth_corner_normals(Mesh& m) {
  const size_t nf = m.face_count();
  std::vector<glm::vec3> face_area(nf);
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, nf, 4096),
      [&](const tbb::blocked_range<size_t>& range) {
        for (size_t f = range.begin(); f != range.end(); ++f) {
          const uint32_t b = m.face_begin[f], n = m.face_size(f);
          const glm::vec3 o = m.positions[m.corner_vertex[b]];
          glm::vec3 a(0.0f);
          for (uint32_t i = 1; i + 1 < n; ++i)
            a += glm::cross(m.positions[m.corner_vertex[b + i]] - o,
                            m.positions[m.corner_vertex[b + i + 1]] - o);
          face_area[f] = 0.5f * a;
        }
      },
      tbb::static_partitioner());
  std::vector<glm::vec3> vn(m.vertex_count(), glm::vec3(0.0f));
  for (size_t f = 0; f < nf; ++f)
    for (uint32_t c = m.face_begin[f]; c < m.face_begin[f + 1]; ++c)
      vn[m.corner_vertex[c]] += face_area[f];
  m.corner_normal.resize(m.corner_count());
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, m.corner_count(), 16384),
      [&](const tbb::blocked_range<size_t>& range) {
        for (size_t c = range.begin(); c != range.end(); ++c) {
          const glm::vec3 n = vn[m.corner_vertex[c]];
          const float len = glm::length(n);
          m.corner_normal[c] = len > 0.0f ? n / len : glm::vec3(0.0f, 0.0f, 1.0f);
        }
      },
      tbb::static_partitioner());
}

}  // namespace kiln
