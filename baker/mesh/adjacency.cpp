#include "baker/mesh/adjacency.h"

#include <algorithm>
#include <atomic>
#include <stdexcept>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include "baker/mesh/huge_pages.h"

namespace kiln {
namespace {

// Buckets up to this size (the usual vertex valence and more) are sorted on
// the stack as packed (upper vertex, corner) keys; bigger ones in place.
constexpr uint32_t kStackBucket = 32;
// Marks, in the sorted corner list, the first corner of each edge's run.
constexpr uint32_t kRunStart = 0x80000000u;

template <class F>
void parallel_ranges(size_t n, size_t grain, F&& body) {
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, n, grain),
      [&](const tbb::blocked_range<size_t>& r) { body(r.begin(), r.end()); },
      tbb::static_partitioner());
}

}  // namespace

void build_adjacency(const Mesh& mesh, Adjacency& adj) {
  const size_t nv = mesh.vertex_count(), nf = mesh.face_count(), nc = mesh.corner_count();
  if (nc > kMaxAdjacencyCorners)
    throw std::length_error("mesh has " + std::to_string(nc) +
                            " corners, more than the adjacency cap of " +
                            std::to_string(kMaxAdjacencyCorners));
  adj.built_vertices = nv;
  adj.built_faces = nf;
  adj.built_corners = nc;
  const uint32_t* cv = mesh.corner_vertex.data();
  const uint32_t* fb = mesh.face_begin.data();

  // Output arrays double as workspace until their own pass, so a build
  // touches little memory beyond its result: corner_face holds the corners
  // sorted by lower vertex, corner_edge their upper vertices.
  resize_huge(adj.corner_edge, nc);
  resize_huge(adj.corner_face, nc);
  resize_huge(adj.vertex_corner, nv);
  resize_huge(adj.opposite, nc);
  resize_huge(adj.build_scratch, 2 * nv);
  uint32_t* sorted = adj.corner_face.data();
  uint32_t* sorted_upper = adj.corner_edge.data();
  uint32_t* start = adj.build_scratch.data();
  uint32_t* edge_end = start + nv;

  // Counting sort of half-edges by lower vertex. The order inside a bucket
  // does not matter: each bucket is sorted by (upper vertex, corner) below.
  std::fill(start, start + nv, 0u);
  for (size_t f = 0; f < nf; ++f) {
    const uint32_t b = fb[f], e = fb[f + 1];
    for (uint32_t c = b; c < e; ++c) ++start[std::min(cv[c], cv[c + 1 < e ? c + 1 : b])];
  }
  uint32_t sum = 0;
  for (size_t v = 0; v < nv; ++v) sum = start[v] += sum;
  for (size_t f = 0; f < nf; ++f) {
    const uint32_t b = fb[f], e = fb[f + 1];
    for (uint32_t c = b; c < e; ++c) {
      const uint32_t u = cv[c], w = cv[c + 1 < e ? c + 1 : b];
      const uint32_t at = --start[std::min(u, w)];
      sorted[at] = c;
      sorted_upper[at] = std::max(u, w);
    }
  }
  auto bucket_end = [&](size_t v) { return v + 1 < nv ? start[v + 1] : uint32_t(nc); };

  // Sort each bucket by (upper vertex, corner), mark where each edge's run
  // starts and count the bucket's edges.
  parallel_ranges(nv, 4096, [&](size_t v0, size_t v1) {
    uint64_t keys[kStackBucket];
    for (size_t v = v0; v < v1; ++v) {
      uint32_t* first = sorted + start[v];
      const uint32_t* upper = sorted_upper + start[v];
      const uint32_t n = bucket_end(v) - start[v];
      if (n <= kStackBucket) {
        for (uint32_t i = 0; i < n; ++i) {
          const uint64_t k = uint64_t(upper[i]) << 32 | first[i];
          uint32_t j = i;
          for (; j > 0 && keys[j - 1] > k; --j) keys[j] = keys[j - 1];
          keys[j] = k;
        }
      } else {
        std::vector<uint64_t> big(n);
        for (uint32_t i = 0; i < n; ++i) big[i] = uint64_t(upper[i]) << 32 | first[i];
        std::sort(big.begin(), big.end());
        for (uint32_t i = 0; i < n; ++i) first[i] = uint32_t(big[i]);
        uint32_t edges = 0;
        for (uint32_t i = 0; i < n; ++i) {
          const bool run = i == 0 || (big[i] >> 32) != (big[i - 1] >> 32);
          edges += run;
          first[i] |= run ? kRunStart : 0u;
        }
        edge_end[v] = edges;
        continue;
      }
      uint32_t edges = 0;
      for (uint32_t i = 0; i < n; ++i) {
        const bool run = i == 0 || (keys[i] >> 32) != (keys[i - 1] >> 32);
        edges += run;
        first[i] = uint32_t(keys[i]) | (run ? kRunStart : 0u);
      }
      edge_end[v] = edges;
    }
  });
  sum = 0;
  for (size_t v = 0; v < nv; ++v) sum = edge_end[v] += sum;
  const size_t ne = sum;

  // Edges in bucket order are edges in (lower, upper) order. Per vertex,
  // vertex_corner is the least outgoing half-edge in the order (has an
  // opposite, index), packed as kRunStart | index while it is built: a
  // minimum, so the same whatever order threads offer candidates in.
  resize_huge(adj.edge_corner, ne);
  resize_huge(adj.edge_uses, ne);
  uint32_t* opposite = adj.opposite.data();
  uint32_t* corner_edge = adj.corner_edge.data();
  uint32_t* vc = adj.vertex_corner.data();
  parallel_ranges(nv, 16384, [&](size_t v0, size_t v1) { std::fill(vc + v0, vc + v1, kInvalid); });
  auto offer = [&](uint32_t c, bool has_opposite) {
    const uint32_t key = c | (has_opposite ? kRunStart : 0u);
    std::atomic_ref<uint32_t> slot(vc[cv[c]]);
    uint32_t cur = slot.load(std::memory_order_relaxed);
    while (key < cur && !slot.compare_exchange_weak(cur, key, std::memory_order_relaxed)) {
    }
  };
  parallel_ranges(nv, 4096, [&](size_t v0, size_t v1) {
    for (size_t v = v0; v < v1; ++v) {
      const uint32_t* i = sorted + start[v];
      const uint32_t* last = sorted + bucket_end(v);
      uint32_t e = v > 0 ? edge_end[v - 1] : 0;
      while (i < last) {
        const uint32_t* end = i + 1;
        while (end < last && !(*end & kRunStart)) ++end;
        const uint32_t c0 = *i & ~kRunStart;
        adj.edge_corner[e] = c0;
        adj.edge_uses[e] = uint32_t(end - i);
        if (end - i == 2 && cv[c0] != cv[i[1]]) {
          const uint32_t c1 = i[1];
          opposite[c0] = c1;
          opposite[c1] = c0;
          corner_edge[c0] = corner_edge[c1] = e;
          offer(c0, true);
          offer(c1, true);
        } else {
          for (const uint32_t* k = i; k < end; ++k) {
            const uint32_t c = *k & ~kRunStart;
            opposite[c] = kInvalid;
            corner_edge[c] = e;
            offer(c, false);
          }
        }
        i = end;
        ++e;
      }
    }
  });
  parallel_ranges(nv, 16384, [&](size_t v0, size_t v1) {
    for (size_t v = v0; v < v1; ++v)
      if (vc[v] != kInvalid) vc[v] &= ~kRunStart;
  });

  parallel_ranges(nf, 8192, [&](size_t f0, size_t f1) {
    for (size_t f = f0; f < f1; ++f) std::fill(sorted + fb[f], sorted + fb[f + 1], uint32_t(f));
  });
}

Adjacency build_adjacency(const Mesh& mesh) {
  Adjacency adj;
  build_adjacency(mesh, adj);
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
