#include "baker/mesh/adjacency.h"

#include <algorithm>
#include <stdexcept>
#include <string>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

namespace kiln {
namespace {

// Buckets up to this size (the usual vertex valence and more) are sorted on
// the stack as packed (upper vertex, corner) keys; bigger ones in place.
constexpr uint32_t kStackBucket = 32;
// Marks, in the sorted corner list, the first corner of each edge's run; in
// vertex_corner candidates, a half-edge that has an opposite.
constexpr uint32_t kRunStart = 0x80000000u;
// Face passes run as a few static chunks of whole faces, one per thread, each
// with a private per-vertex array; small meshes take one chunk.
constexpr size_t kMaxChunks = 8;
constexpr size_t kMinChunkCorners = size_t(1) << 16;

template <class F>
void parallel_ranges(size_t n, size_t grain, F&& body) {
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, n, grain),
      [&](const tbb::blocked_range<size_t>& r) { body(r.begin(), r.end()); },
      tbb::static_partitioner());
}

// Face ranges of about equal corner counts: chunk k is faces
// [bounds[k], bounds[k + 1]).
std::vector<size_t> face_chunks(const Mesh& mesh) {
  const size_t nc = mesh.corner_count();
  const size_t threads = size_t(std::max(1, tbb::this_task_arena::max_concurrency()));
  const size_t chunks = std::max<size_t>(1, std::min({kMaxChunks, threads, nc / kMinChunkCorners}));
  std::vector<size_t> bounds(chunks + 1, mesh.face_count());
  bounds[0] = 0;
  for (size_t k = 1; k < chunks; ++k)
    bounds[k] = size_t(std::lower_bound(mesh.face_begin.begin(), mesh.face_begin.end() - 1,
                                        uint32_t(nc * k / chunks)) -
                       mesh.face_begin.begin());
  return bounds;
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

  // The result does not depend on how many chunks there are: chunks only
  // fill buckets (each sorted fully below) and take minima.
  const std::vector<size_t> chunk = face_chunks(mesh);
  const size_t chunks = chunk.size() - 1;
  auto for_each_chunk = [&](auto&& body) {
    parallel_ranges(chunks, 1, [&](size_t k0, size_t k1) {
      for (size_t k = k0; k < k1; ++k) body(k, chunk[k], chunk[k + 1]);
    });
  };

  // Output arrays double as workspace until their own pass, so a build
  // touches little memory beyond its result: corner_face holds the corners
  // sorted by lower vertex, corner_edge their upper vertices.
  adj.corner_edge.resize(nc);
  adj.corner_face.resize(nc);
  adj.vertex_corner.resize(nv);
  adj.opposite.resize(nc);
  adj.build_scratch.resize((chunks + 1) * nv);
  uint32_t* sorted = adj.corner_face.data();
  uint32_t* sorted_upper = adj.corner_edge.data();
  auto chunk_array = [&](size_t k) { return adj.build_scratch.data() + k * nv; };
  uint32_t* edge_end = chunk_array(chunks);

  // Counting sort of half-edges by lower vertex, each chunk counting into its
  // own array. The order inside a bucket does not matter: each bucket is
  // sorted by (upper vertex, corner) below.
  for_each_chunk([&](size_t k, size_t f0, size_t f1) {
    uint32_t* count = chunk_array(k);
    std::fill(count, count + nv, 0u);
    for (size_t f = f0; f < f1; ++f) {
      const uint32_t b = fb[f], e = fb[f + 1];
      for (uint32_t c = b; c < e; ++c) ++count[std::min(cv[c], cv[c + 1 < e ? c + 1 : b])];
    }
  });
  // Exclusive prefix sum in (vertex, chunk) order, by blocks of vertices.
  constexpr size_t kScanBlock = 16384;
  const size_t blocks = (nv + kScanBlock - 1) / kScanBlock;
  std::vector<uint32_t> block_base(blocks + 1, 0);
  parallel_ranges(blocks, 1, [&](size_t b0, size_t b1) {
    for (size_t b = b0; b < b1; ++b) {
      uint32_t total = 0;
      for (size_t k = 0; k < chunks; ++k) {
        const uint32_t* count = chunk_array(k);
        for (size_t v = b * kScanBlock; v < std::min(nv, (b + 1) * kScanBlock); ++v)
          total += count[v];
      }
      block_base[b + 1] = total;
    }
  });
  for (size_t b = 0; b < blocks; ++b) block_base[b + 1] += block_base[b];
  parallel_ranges(blocks, 1, [&](size_t b0, size_t b1) {
    for (size_t b = b0; b < b1; ++b) {
      uint32_t sum = block_base[b];
      for (size_t v = b * kScanBlock; v < std::min(nv, (b + 1) * kScanBlock); ++v)
        for (size_t k = 0; k < chunks; ++k) {
          uint32_t& slot = chunk_array(k)[v];
          const uint32_t n = slot;
          slot = sum;
          sum += n;
        }
    }
  });
  for_each_chunk([&](size_t k, size_t f0, size_t f1) {
    uint32_t* at = chunk_array(k);
    for (size_t f = f0; f < f1; ++f) {
      const uint32_t b = fb[f], e = fb[f + 1];
      for (uint32_t c = b; c < e; ++c) {
        const uint32_t u = cv[c], w = cv[c + 1 < e ? c + 1 : b];
        const uint32_t i = at[std::min(u, w)]++;
        sorted[i] = c;
        sorted_upper[i] = std::max(u, w);
      }
    }
  });
  // The last chunk's cursors now stand at the end of each bucket.
  const uint32_t* ends = chunk_array(chunks - 1);
  auto bucket_begin = [&](size_t v) { return v > 0 ? ends[v - 1] : 0u; };

  // Sort each bucket by (upper vertex, corner), mark where each edge's run
  // starts and count the bucket's edges.
  parallel_ranges(nv, 4096, [&](size_t v0, size_t v1) {
    uint64_t keys[kStackBucket];
    for (size_t v = v0; v < v1; ++v) {
      uint32_t* first = sorted + bucket_begin(v);
      const uint32_t* upper = sorted_upper + bucket_begin(v);
      const uint32_t n = ends[v] - bucket_begin(v);
      if (n <= kStackBucket) {
        for (uint32_t i = 0; i < n; ++i) {
          const uint64_t key = uint64_t(upper[i]) << 32 | first[i];
          uint32_t j = i;
          for (; j > 0 && keys[j - 1] > key; --j) keys[j] = keys[j - 1];
          keys[j] = key;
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
  uint32_t sum = 0;
  for (size_t v = 0; v < nv; ++v) sum = edge_end[v] += sum;
  const size_t ne = sum;

  // Edges in bucket order are edges in (lower, upper) order.
  adj.edge_corner.resize(ne);
  adj.edge_uses.resize(ne);
  uint32_t* opposite = adj.opposite.data();
  uint32_t* corner_edge = adj.corner_edge.data();
  parallel_ranges(nv, 4096, [&](size_t v0, size_t v1) {
    for (size_t v = v0; v < v1; ++v) {
      const uint32_t* i = sorted + bucket_begin(v);
      const uint32_t* last = sorted + ends[v];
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
        } else {
          for (const uint32_t* k = i; k < end; ++k) {
            const uint32_t c = *k & ~kRunStart;
            opposite[c] = kInvalid;
            corner_edge[c] = e;
          }
        }
        i = end;
        ++e;
      }
    }
  });

  // corner_face over the sorted list, and per vertex the least outgoing
  // half-edge in the order (has an opposite, index), packed as
  // kRunStart | index: each chunk takes minima in its own array (the counts
  // are spent), then the arrays are merged.
  for_each_chunk([&](size_t k, size_t f0, size_t f1) {
    uint32_t* least = chunk_array(k);
    std::fill(least, least + nv, kInvalid);
    for (size_t f = f0; f < f1; ++f)
      for (uint32_t c = fb[f]; c < fb[f + 1]; ++c) {
        sorted[c] = uint32_t(f);
        const uint32_t key = c | (opposite[c] != kInvalid ? kRunStart : 0u);
        uint32_t& slot = least[cv[c]];
        slot = std::min(slot, key);
      }
  });
  uint32_t* vc = adj.vertex_corner.data();
  parallel_ranges(nv, 16384, [&](size_t v0, size_t v1) {
    for (size_t v = v0; v < v1; ++v) {
      uint32_t key = kInvalid;
      for (size_t k = 0; k < chunks; ++k) key = std::min(key, chunk_array(k)[v]);
      vc[v] = key == kInvalid ? kInvalid : key & ~kRunStart;
    }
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
