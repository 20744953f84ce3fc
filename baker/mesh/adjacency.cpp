#include "baker/mesh/adjacency.h"

#include <algorithm>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

namespace kiln {
namespace {

// Buckets with more entries than this are sorted with std::sort; smaller ones
// (the usual vertex valence) by insertion sort, which is faster there.
constexpr uint32_t kInsertionSortMax = 16;

template <class F>
void parallel_over(size_t n, size_t grain, F&& body) {
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, n, grain),
      [&](const tbb::blocked_range<size_t>& r) {
        for (size_t i = r.begin(); i != r.end(); ++i) body(i);
      },
      tbb::static_partitioner());
}

}  // namespace

Adjacency build_adjacency(const Mesh& mesh) {
  const size_t nv = mesh.vertex_count(), nf = mesh.face_count(), nc = mesh.corner_count();
  Adjacency adj;
  adj.built_vertices = nv;
  adj.built_faces = nf;
  adj.built_corners = nc;
  adj.corner_face.resize(nc);
  parallel_over(nf, 4096, [&](size_t f) {
    for (uint32_t c = mesh.face_begin[f]; c < mesh.face_begin[f + 1]; ++c)
      adj.corner_face[c] = uint32_t(f);
  });

  // Per corner: the other end of its half-edge.
  std::vector<uint32_t> to(nc);
  parallel_over(nf, 4096, [&](size_t f) {
    const uint32_t b = mesh.face_begin[f], e = mesh.face_begin[f + 1];
    for (uint32_t c = b; c + 1 < e; ++c) to[c] = mesh.corner_vertex[c + 1];
    if (e > b) to[e - 1] = mesh.corner_vertex[b];
  });

  // Counting sort of half-edges by lower vertex; the scatter runs in corner
  // order, so each bucket starts sorted by corner.
  std::vector<uint32_t> bucket(nv + 1, 0);
  for (size_t c = 0; c < nc; ++c) ++bucket[std::min(mesh.corner_vertex[c], to[c]) + 1];
  for (size_t v = 0; v < nv; ++v) bucket[v + 1] += bucket[v];
  std::vector<uint32_t> sorted(nc);
  {
    std::vector<uint32_t> fill(bucket.begin(), bucket.end() - 1);
    for (size_t c = 0; c < nc; ++c)
      sorted[fill[std::min(mesh.corner_vertex[c], to[c])]++] = uint32_t(c);
  }
  auto upper = [&](uint32_t c) { return std::max(mesh.corner_vertex[c], to[c]); };

  // Sort each bucket by (upper vertex, corner) and count its edges.
  std::vector<uint32_t> edge_begin(nv + 1, 0);
  parallel_over(nv, 2048, [&](size_t v) {
    uint32_t* first = sorted.data() + bucket[v];
    uint32_t* last = sorted.data() + bucket[v + 1];
    if (last - first <= kInsertionSortMax) {
      for (uint32_t* i = first + 1; i < last; ++i) {
        const uint32_t c = *i, key = upper(c);
        uint32_t* j = i;
        for (; j > first && upper(j[-1]) > key; --j) *j = j[-1];
        *j = c;
      }
    } else {
      std::sort(first, last, [&](uint32_t x, uint32_t y) {
        const uint32_t ux = upper(x), uy = upper(y);
        return ux != uy ? ux < uy : x < y;
      });
    }
    uint32_t edges = 0;
    for (uint32_t* i = first; i < last; ++i)
      if (i == first || upper(i[-1]) != upper(*i)) ++edges;
    edge_begin[v + 1] = edges;
  });
  for (size_t v = 0; v < nv; ++v) edge_begin[v + 1] += edge_begin[v];

  const size_t ne = edge_begin[nv];
  adj.corner_edge.resize(nc);
  adj.edge_corner.resize(ne);
  adj.edge_uses.resize(ne);
  adj.opposite.assign(nc, kInvalid);
  parallel_over(nv, 2048, [&](size_t v) {
    const uint32_t* first = sorted.data() + bucket[v];
    const uint32_t* last = sorted.data() + bucket[v + 1];
    uint32_t e = edge_begin[v];
    for (const uint32_t* run = first; run < last; ++e) {
      const uint32_t key = upper(*run);
      const uint32_t* end = run + 1;
      while (end < last && upper(*end) == key) ++end;
      adj.edge_corner[e] = *run;
      adj.edge_uses[e] = uint32_t(end - run);
      for (const uint32_t* i = run; i < end; ++i) adj.corner_edge[*i] = e;
      if (end - run == 2 && mesh.corner_vertex[run[0]] != mesh.corner_vertex[run[1]]) {
        adj.opposite[run[0]] = run[1];
        adj.opposite[run[1]] = run[0];
      }
      run = end;
    }
  });

  adj.vertex_corner.assign(nv, kInvalid);
  for (size_t c = 0; c < nc; ++c) {
    uint32_t& vc = adj.vertex_corner[mesh.corner_vertex[c]];
    if (vc == kInvalid || (adj.opposite[vc] != kInvalid && adj.opposite[c] == kInvalid))
      vc = uint32_t(c);
  }
  return adj;
}

std::vector<float> edge_crease_weights(const Mesh& mesh, const Adjacency& adj) {
  std::vector<float> weights(adj.edge_count(), 0.0f);
  if (mesh.creases.empty()) return weights;
  // Both lists are sorted by (a, b): merge them.
  size_t k = 0;
  for (uint32_t e = 0; e < adj.edge_count() && k < mesh.creases.size(); ++e) {
    uint32_t a, b;
    edge_vertices(mesh, adj, e, a, b);
    while (k < mesh.creases.size() &&
           (mesh.creases[k].a < a || (mesh.creases[k].a == a && mesh.creases[k].b < b)))
      ++k;
    if (k < mesh.creases.size() && mesh.creases[k].a == a && mesh.creases[k].b == b)
      weights[e] = mesh.creases[k].weight;
  }
  return weights;
}

}  // namespace kiln
