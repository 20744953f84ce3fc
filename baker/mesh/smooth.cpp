#include "baker/mesh/smooth.h"

#include <algorithm>
#include <utility>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include "baker/mesh/adjacency.h"
#include "baker/mesh/normals.h"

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
  const Adjacency adj = build_adjacency(mesh);
  const size_t nv = mesh.vertex_count(), ne = adj.edge_count();
  std::vector<uint32_t> ea(ne), eb(ne);
  for (uint32_t e = 0; e < ne; ++e) edge_vertices(mesh, adj, e, ea[e], eb[e]);
  auto is_boundary = [&](uint32_t e) { return adj.edge_uses[e] == 1; };
  Neighbours nb;
  nb.boundary.assign(nv, 0);
  for (uint32_t e = 0; e < ne; ++e)
    if (is_boundary(e)) nb.boundary[ea[e]] = nb.boundary[eb[e]] = 1;
  // A boundary vertex only counts its boundary edges when it slides along
  // the boundary.
  auto counts = [&](uint32_t e, uint32_t v) {
    return !boundary_only_for_boundary || !nb.boundary[v] || is_boundary(e);
  };
  nb.begin.assign(nv + 1, 0);
  for (uint32_t e = 0; e < ne; ++e) {
    if (counts(e, ea[e])) ++nb.begin[ea[e] + 1];
    if (counts(e, eb[e])) ++nb.begin[eb[e] + 1];
  }
  for (size_t v = 0; v < nv; ++v) nb.begin[v + 1] += nb.begin[v];
  nb.adj.resize(nb.begin[nv]);
  // Edges come in (a, b) order: a vertex first meets its lower neighbours
  // (as b, by ascending a), then its higher ones (as a, by ascending b), so
  // every row fills sorted.
  std::vector<uint32_t> fill(nb.begin.begin(), nb.begin.end() - 1);
  for (uint32_t e = 0; e < ne; ++e) {
    if (counts(e, ea[e])) nb.adj[fill[ea[e]]++] = eb[e];
    if (counts(e, eb[e])) nb.adj[fill[eb[e]]++] = ea[e];
  }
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
  if (!mesh.corner_normal.empty()) {
    NormalOptions n;
    n.smoothing_angle_degrees = 180.0f;
    n.split_creases = false;
    mesh.corner_normal = smooth_corner_normals(mesh, build_adjacency(mesh), n);
  }
}

}  // namespace kiln
