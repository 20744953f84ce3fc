#include "baker/mesh/normals.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include "baker/mesh/face_geometry.h"
#include "baker/mesh/walker.h"

namespace kiln {
namespace {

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

double corner_angle(const Mesh& mesh, const Adjacency& adj, uint32_t c) {
  const glm::dvec3 p(mesh.positions[mesh.corner_vertex[c]]);
  const glm::dvec3 a =
      glm::dvec3(mesh.positions[mesh.corner_vertex[next_corner(mesh, adj, c)]]) - p;
  const glm::dvec3 b =
      glm::dvec3(mesh.positions[mesh.corner_vertex[prev_corner(mesh, adj, c)]]) - p;
  const double la = glm::length(a), lb = glm::length(b);
  if (la == 0.0 || lb == 0.0) return 0.0;
  // atan2 of |a x b| and a . b stays accurate for angles near 0 and pi.
  return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b));
}

std::vector<glm::vec3> flat_corner_normals(const Mesh& mesh) {
  std::vector<glm::vec3> normals(mesh.corner_count());
  parallel_over(mesh.face_count(), 1024, [&](size_t f) {
    const glm::vec3 n = face_normal(mesh, f);
    for (uint32_t c = mesh.face_begin[f]; c < mesh.face_begin[f + 1]; ++c) normals[c] = n;
  });
  return normals;
}

std::vector<glm::vec3> smooth_corner_normals(const Mesh& mesh, const Adjacency& adj,
                                             const NormalOptions& options) {
  const size_t nf = mesh.face_count(), nc = mesh.corner_count();
  // Unit face normals in double, zero for faces without area.
  std::vector<glm::dvec3> face_n(nf);
  parallel_over(nf, 1024, [&](size_t f) {
    const glm::dvec3 a = face_area_vector(mesh, f);
    const double len = glm::length(a);
    face_n[f] = len > 0.0 ? a / len : glm::dvec3(0.0);
  });
  // Per corner: its weighted face normal.
  std::vector<glm::dvec3> weighted(nc);
  parallel_over(nc, 4096, [&](size_t c) {
    weighted[c] = face_n[adj.corner_face[c]] * corner_angle(mesh, adj, uint32_t(c));
  });

  // Per edge: can normals be shared across it?
  const double cos_limit = std::cos(
      double(std::clamp(options.smoothing_angle_degrees, 0.0f, 180.0f)) * std::numbers::pi / 180.0);
  const std::vector<float> crease =
      options.split_creases ? edge_crease_weights(mesh, adj) : std::vector<float>();
  std::vector<uint8_t> smooth(adj.edge_count(), 0);
  parallel_over(adj.edge_count(), 4096, [&](size_t e) {
    const uint32_t c = adj.edge_corner[e], o = adj.opposite[c];
    if (o == kInvalid) return;
    if (!crease.empty() && crease[e] > 0.0f) return;
    const double d = glm::dot(face_n[adj.corner_face[c]], face_n[adj.corner_face[o]]);
    // A tolerance of a few ulps so that 180 degrees smooths folded-over faces
    // and coplanar faces count as coplanar.
    smooth[e] = d >= cos_limit - 1e-12;
  });

  std::vector<glm::vec3> normals(nc);
  parallel_over(nc, 2048, [&](size_t start_corner) {
    const uint32_t c = uint32_t(start_corner);
    // Rotating clockwise crosses the edge of half-edge h (to the face whose
    // prev is h's opposite); counter-clockwise crosses the edge of prev(h).
    auto cw = [&](uint32_t h) -> uint32_t {
      if (!smooth[adj.corner_edge[h]]) return kInvalid;
      return next_corner(mesh, adj, adj.opposite[h]);
    };
    auto ccw = [&](uint32_t h) -> uint32_t {
      const uint32_t p = prev_corner(mesh, adj, h);
      return smooth[adj.corner_edge[p]] ? adj.opposite[p] : kInvalid;
    };
    // Find the fan's canonical start: the clockwise-most corner, or the
    // lowest corner index if the fan closes.
    uint32_t first = c, lowest = c;
    bool closed = false;
    for (uint32_t h = cw(c); h != kInvalid; h = cw(h)) {
      if (h == c) {
        closed = true;
        break;
      }
      first = h;
      lowest = std::min(lowest, h);
    }
    if (closed) first = lowest;
    glm::dvec3 sum = weighted[first];
    for (uint32_t h = ccw(first); h != kInvalid && h != first; h = ccw(h)) sum += weighted[h];
    const double len = glm::length(sum);
    if (len > 0.0) {
      normals[c] = glm::vec3(sum / len);
    } else {
      normals[c] = face_normal(mesh, adj.corner_face[c]);
    }
  });
  return normals;
}

}  // namespace kiln
