#include "baker/mesh/normals.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numbers>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include "baker/mesh/face_geometry.h"
#include "baker/mesh/huge_pages.h"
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

namespace {

// acos(x), x clamped to [-1, 1]: Abramowitz and Stegun 4.4.46, one sqrt and
// a degree-7 polynomial, no division; |error| <= 2e-8 before float rounding.
// Hand-written because libm's acosf costs several times as much and the fan
// walk takes one per corner.
float acos_fast(float x) {
  const float a = std::min(std::abs(x), 1.0f);
  // Estrin's scheme: a short dependency chain, so corners overlap.
  const float a2 = a * a, a4 = a2 * a2;
  const float p =
      (1.5707963050f - 0.2145988016f * a) + (0.0889789874f - 0.0501743046f * a) * a2 +
      ((0.0308918810f - 0.0170881256f * a) + (0.0066700901f - 0.0012624911f * a) * a2) * a4;
  const float r = std::sqrt(1.0f - a) * p;
  return x < 0.0f ? std::numbers::pi_v<float> - r : r;
}

// The unit vector along d, or zero (and false) for a zero vector.
bool unit_edge(glm::vec3 d, glm::vec3& out) {
  const float l2 = glm::dot(d, d);
  if (l2 == 0.0f) {
    out = glm::vec3(0.0f);
    return false;
  }
  out = d * (1.0f / std::sqrt(l2));
  return true;
}

typedef float f32x4 __attribute__((vector_size(16)));
typedef int32_t i32x4 __attribute__((vector_size(16)));

// Lane-wise mask ? a : b, for the all-ones / all-zeros masks that vector
// comparisons give (written with bit operations: GCC and Clang agree on them).
f32x4 select(i32x4 mask, f32x4 a, f32x4 b) {
  return (f32x4)((mask & (i32x4)a) | (~mask & (i32x4)b));
}

// Lane i takes lane i - 1 (lane 0 takes lane 3).
f32x4 rotate_back(f32x4 v) {
  return f32x4{v[3], v[0], v[1], v[2]};
}

f32x4 sqrt4(f32x4 v) {
  for (int i = 0; i < 4; ++i) v[i] = std::sqrt(v[i]);  // one sqrtps
  return v;
}

// acos_fast on four lanes.
f32x4 acos_fast4(f32x4 x) {
  const f32x4 zero{}, one = zero + 1.0f;
  f32x4 a = select(x < zero, -x, x);
  a = select(a > one, one, a);
  const f32x4 a2 = a * a, a4 = a2 * a2;
  const f32x4 p =
      (1.5707963050f - 0.2145988016f * a) + (0.0889789874f - 0.0501743046f * a) * a2 +
      ((0.0308918810f - 0.0170881256f * a) + (0.0066700901f - 0.0012624911f * a) * a2) * a4;
  const f32x4 r = sqrt4(one - a) * p;
  return select(x < zero, std::numbers::pi_v<float> - r, r);
}

// The interior angles of a quad with corner positions p[0..3], 0 at a
// zero-length edge: the same arithmetic as acos_fast over unit edges, with
// the four corners in the lanes of one vector (quads are the common face).
f32x4 quad_angles(const glm::vec3 p[4]) {
  f32x4 ex, ey, ez;  // edge i runs from corner i to corner i + 1
  for (int i = 0; i < 4; ++i) {
    const glm::vec3 e = p[(i + 1) & 3] - p[i];
    ex[i] = e.x;
    ey[i] = e.y;
    ez[i] = e.z;
  }
  const f32x4 zero{}, one = zero + 1.0f;
  const f32x4 l2 = ex * ex + ey * ey + ez * ez;
  const f32x4 inv = select(l2 > zero, one / sqrt4(l2), zero);
  ex *= inv;
  ey *= inv;
  ez *= inv;
  // Corner i lies between edge i - 1 (reversed) and edge i.
  const f32x4 d = -(rotate_back(ex) * ex + rotate_back(ey) * ey + rotate_back(ez) * ez);
  return select((inv > zero) & (rotate_back(inv) > zero), acos_fast4(d), zero);
}

// What the fan walk needs about a mesh, with its options folded in.
struct NormalContext {
  const glm::vec3* pos;
  const uint32_t* cv;
  const uint32_t* fb;
  const Adjacency& adj;
  const std::vector<EdgeCrease>* creases;  // null when creases do not split
  float cos_limit;

  // Unit normal of face f (Newell's vector as a fan of cross products from
  // the first corner, which keeps precision far from the origin), zero for a
  // face without area.
  glm::vec3 face_unit_normal(uint32_t f) const {
    const uint32_t b = fb[f], e = fb[f + 1];
    const glm::vec3 o = pos[cv[b]];
    glm::vec3 a(0.0f);
    for (uint32_t c = b + 1; c + 1 < e; ++c) a += glm::cross(pos[cv[c]] - o, pos[cv[c + 1]] - o);
    const float len = glm::length(a);
    return len > 0.0f ? a / len : glm::vec3(0.0f);
  }
  // Interior angle at corner c of face f, 0 at a zero-length edge.
  float angle(uint32_t f, uint32_t c) const {
    const uint32_t b = fb[f], e = fb[f + 1];
    const glm::vec3 p = pos[cv[c]];
    glm::vec3 a, d;
    const bool ok = unit_edge(pos[cv[c + 1 == e ? b : c + 1]] - p, a);
    return unit_edge(pos[cv[c == b ? e - 1 : c - 1]] - p, d) && ok ? acos_fast(glm::dot(a, d))
                                                                   : 0.0f;
  }
  uint32_t prev(uint32_t c) const {
    const uint32_t f = adj.corner_face[c];
    return c == fb[f] ? fb[f + 1] - 1 : c - 1;
  }
  bool creased(uint32_t u, uint32_t w) const {
    if (!creases || creases->empty()) return false;
    const EdgeCrease key{std::min(u, w), std::max(u, w), 0.0f};
    auto it = std::lower_bound(creases->begin(), creases->end(), key,
                               [](const EdgeCrease& x, const EdgeCrease& y) {
                                 return x.a != y.a ? x.a < y.a : x.b < y.b;
                               });
    return it != creases->end() && it->a == key.a && it->b == key.b && it->weight > 0.0f;
  }
  // Can normals be shared across the edge u-w between two corners with
  // weighted normals a and b (of lengths la and lb)? That is: is the angle
  // between their faces at most the smoothing angle. A tolerance of a few
  // float ulps so that 180 degrees smooths folded-over faces and coplanar
  // faces count as coplanar; a face without area counts as perpendicular.
  bool smooth(glm::vec3 a, float la, glm::vec3 b, float lb, uint32_t u, uint32_t w) const {
    const float limit = cos_limit - 1e-6f;
    const bool within = la > 0.0f && lb > 0.0f ? glm::dot(a, b) >= limit * la * lb : limit <= 0.0f;
    return within && !creased(u, w);
  }
  // A corner's weighted normal: its face's unit normal n times its interior
  // angle, which is floored far below any real angle so that a corner on a
  // zero-length edge still carries its face's direction (for the smoothing
  // test and a run of nothing else) while adding nothing to a sum.
  static glm::vec3 weighted_normal(glm::vec3 n, float angle) { return n * std::max(angle, 1e-12f); }
};

// Fans up to this many corners are summed from stack arrays; longer ones
// (rare) corner by corner.
constexpr size_t kFanMax = 64;

glm::vec3 lone_corner_normal(const NormalContext& ctx, uint32_t c);

// Normals of the fan around vertex v that starts at vertex_corner[v]: each
// smooth run summed once, counter-clockwise from its clockwise-most corner
// (from its lowest corner when the whole fan closes smoothly). Returns how
// many corners it wrote. On entry out[c] holds the unit normal of c's face
// (zero without area) for each corner c of the fan; no other fan reads or
// writes these corners.
size_t fan_normals(const NormalContext& ctx, uint32_t v, glm::vec3* out) {
  const uint32_t h0 = ctx.adj.vertex_corner[v];
  if (h0 == kInvalid) return 0;
  // Separate arrays, not an array of structs: building a struct on the stack
  // and copying it stalls on store forwarding.
  uint32_t corner[kFanMax], prev_vertex[kFanMax];
  bool smooth_to_next[kFanMax];
  glm::vec3 weighted[kFanMax];
  float weight[kFanMax];
  size_t k = 0;
  uint32_t h = h0;
  do {
    if (k == kFanMax) {
      size_t n = 0;
      h = h0;
      do {
        out[h] = lone_corner_normal(ctx, h);
        ++n;
        h = ctx.adj.opposite[ctx.prev(h)];
      } while (h != kInvalid && h != h0);
      return n;
    }
    const uint32_t p = ctx.prev(h);
    corner[k] = h;
    prev_vertex[k] = ctx.cv[p];
    weighted[k] = out[h];
    weight[k] = glm::length(weighted[k]);
    ++k;
    h = ctx.adj.opposite[p];
  } while (h != kInvalid && h != h0);
  // Crossing from corner i to i + 1 crosses the edge of prev(corner i).
  for (size_t i = 0; i + 1 < k; ++i)
    smooth_to_next[i] =
        ctx.smooth(weighted[i], weight[i], weighted[i + 1], weight[i + 1], v, prev_vertex[i]);
  smooth_to_next[k - 1] = h == h0 && ctx.smooth(weighted[k - 1], weight[k - 1], weighted[0],
                                                weight[0], v, prev_vertex[k - 1]);
  size_t first = k;  // a run start: just after a hard crossing
  for (size_t i = 0; i < k && first == k; ++i)
    if (!smooth_to_next[i]) first = (i + 1) % k;
  if (first == k) {
    first = 0;
    for (size_t i = 1; i < k; ++i)
      if (corner[i] < corner[first]) first = i;
  }
  for (size_t done = 0, i = first; done < k;) {
    // One smooth run from i: sum it, then write its corners.
    glm::vec3 sum(0.0f);
    size_t len = 0;
    for (size_t j = i;;) {
      sum += weighted[j];
      ++len;
      if (!smooth_to_next[j] || done + len == k) break;
      if (++j == k) j = 0;
    }
    const float l = glm::length(sum);
    for (size_t n = 0; n < len; ++n) {
      out[corner[i]] = l > 0.0f ? sum / l : glm::vec3(0, 0, 1);
      if (++i == k) i = 0;
    }
    done += len;
  }
  return k;
}

// Corner c of a fan that the vertex walk did not reach (a second fan of a
// non-manifold vertex): walks its own fan as corners did before vertices.
glm::vec3 lone_corner_normal(const NormalContext& ctx, uint32_t c) {
  const Adjacency& adj = ctx.adj;
  auto next = [&](uint32_t h) {
    const uint32_t f = adj.corner_face[h];
    return h + 1 == ctx.fb[f + 1] ? ctx.fb[f] : h + 1;
  };
  auto across = [&](uint32_t h) {  // across the edge of half-edge h
    const uint32_t o = adj.opposite[h];
    if (o == kInvalid) return false;
    const glm::vec3 a = ctx.face_unit_normal(adj.corner_face[h]);
    const glm::vec3 b = ctx.face_unit_normal(adj.corner_face[o]);
    return ctx.smooth(a, glm::length(a), b, glm::length(b), ctx.cv[h], ctx.cv[o]);
  };
  auto cw = [&](uint32_t h) { return across(h) ? next(adj.opposite[h]) : kInvalid; };
  auto ccw = [&](uint32_t h) {
    const uint32_t p = ctx.prev(h);
    return across(p) ? adj.opposite[p] : kInvalid;
  };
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
  auto weighted = [&](uint32_t h) {
    const uint32_t f = adj.corner_face[h];
    return NormalContext::weighted_normal(ctx.face_unit_normal(f), ctx.angle(f, h));
  };
  glm::vec3 sum = weighted(first);
  for (uint32_t h = ccw(first); h != kInvalid && h != first; h = ccw(h)) sum += weighted(h);
  const float l = glm::length(sum);
  return l > 0.0f ? sum / l : glm::vec3(0, 0, 1);
}

}  // namespace

void smooth_corner_normals(const Mesh& mesh, const Adjacency& adj, const NormalOptions& options,
                           std::vector<glm::vec3>& out) {
  const size_t nv = mesh.vertex_count(), nc = mesh.corner_count();
  const NormalContext ctx{
      mesh.positions.data(),
      mesh.corner_vertex.data(),
      mesh.face_begin.data(),
      adj,
      options.split_creases ? &mesh.creases : nullptr,
      float(std::cos(double(std::clamp(options.smoothing_angle_degrees, 0.0f, 180.0f)) *
                     std::numbers::pi / 180.0))};
  resize_huge(out, nc);
  // Weighted corner normals face by face, parked in the corners: each fan
  // reads exactly the corners it then overwrites.
  parallel_over(mesh.face_count(), 4096, [&](size_t f) {
    const glm::vec3 n = ctx.face_unit_normal(uint32_t(f));
    const uint32_t b = mesh.face_begin[f], e = mesh.face_begin[f + 1];
    if (n == glm::vec3(0.0f)) {
      std::fill(out.begin() + b, out.begin() + e, n);
      return;
    }
    if (e - b == 4) {
      const glm::vec3 p[4] = {ctx.pos[ctx.cv[b]], ctx.pos[ctx.cv[b + 1]], ctx.pos[ctx.cv[b + 2]],
                              ctx.pos[ctx.cv[b + 3]]};
      const f32x4 angle = quad_angles(p);
      for (uint32_t i = 0; i < 4; ++i) out[b + i] = NormalContext::weighted_normal(n, angle[i]);
      return;
    }
    for (uint32_t c = b; c < e; ++c)
      out[c] = NormalContext::weighted_normal(n, ctx.angle(uint32_t(f), c));
  });
  std::atomic<size_t> written{0};
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, nv, 4096),
      [&](const tbb::blocked_range<size_t>& r) {
        size_t n = 0;
        for (size_t v = r.begin(); v != r.end(); ++v)
          n += fan_normals(ctx, uint32_t(v), out.data());
        written += n;
      },
      tbb::static_partitioner());
  if (written == nc) return;
  // Some vertex has more than one fan: find the corners no walk reached.
  std::vector<uint8_t> reached(nc, 0);
  parallel_over(nv, 4096, [&](size_t v) {
    const uint32_t h0 = adj.vertex_corner[v];
    if (h0 == kInvalid) return;
    uint32_t h = h0;
    do {
      reached[h] = 1;
      h = adj.opposite[ctx.prev(h)];
    } while (h != kInvalid && h != h0);
  });
  parallel_over(nc, 4096, [&](size_t c) {
    if (!reached[c]) out[c] = lone_corner_normal(ctx, uint32_t(c));
  });
}

std::vector<glm::vec3> smooth_corner_normals(const Mesh& mesh, const Adjacency& adj,
                                             const NormalOptions& options) {
  std::vector<glm::vec3> out;
  smooth_corner_normals(mesh, adj, options, out);
  return out;
}

std::vector<glm::vec3> vertex_normals(const Mesh& mesh) {
  std::vector<glm::dvec3> sum(mesh.vertex_count(), glm::dvec3(0.0));
  if (!mesh.corner_normal.empty()) {
    for (size_t c = 0; c < mesh.corner_count(); ++c)
      sum[mesh.corner_vertex[c]] += glm::dvec3(mesh.corner_normal[c]);
  } else {
    for (size_t f = 0; f < mesh.face_count(); ++f) {
      const glm::dvec3 a = face_area_vector(mesh, f);
      for (uint32_t c = mesh.face_begin[f]; c < mesh.face_begin[f + 1]; ++c)
        sum[mesh.corner_vertex[c]] += a;
    }
  }
  std::vector<glm::vec3> out(sum.size());
  for (size_t v = 0; v < sum.size(); ++v) {
    const double len = glm::length(sum[v]);
    out[v] = len > 0.0 ? glm::vec3(sum[v] / len) : glm::vec3(0.0f);
  }
  return out;
}

}  // namespace kiln
