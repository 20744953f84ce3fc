#include "baker/mesh/tangents.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <stdexcept>

#include "baker/mesh/mesh_ids.h"

namespace kiln {
namespace {

constexpr double kTiny = std::numeric_limits<float>::min();  // the reference's NotZero
bool not_zero(double x) {
  return std::abs(x) > kTiny;
}
bool not_zero(const glm::dvec3& v) {
  return not_zero(v.x) || not_zero(v.y) || not_zero(v.z);
}
glm::dvec3 normalize_or_keep(const glm::dvec3& v) {
  return not_zero(v) ? glm::normalize(v) : v;
}

struct Tri {
  std::array<uint32_t, 3> corner;  // mesh corners
  uint32_t face = 0;
  glm::dvec3 os{0.0}, ot{0.0};
  bool orient = false;      // orientation preserving (UV area > 0)
  bool any = true;          // groups with any orientation (no usable UV derivatives)
  bool degenerate = false;  // two corners on one welded vertex
  std::array<uint32_t, 3> neighbor{kInvalid, kInvalid, kInvalid};  // across edge i -> i + 1
  std::array<uint32_t, 3> group{kInvalid, kInvalid, kInvalid};
};

struct Group {
  uint32_t vertex;  // welded vertex
  bool orient;
  std::vector<uint32_t> tris;
};

class Generator {
 public:
  explicit Generator(const Mesh& m) : m_(m) {}

  std::vector<glm::vec4> run() {
    triangulate();
    weld();
    init_triangles();
    build_neighbors();
    build_groups();
    return evaluate();
  }

 private:
  glm::dvec3 pos(uint32_t c) const { return glm::dvec3(m_.positions[m_.corner_vertex[c]]); }
  glm::dvec3 nrm(uint32_t c) const { return glm::dvec3(m_.corner_normal[c]); }
  // MikkTSpace's texture space has v growing upwards, glTF's (kiln's) has v
  // growing downwards from the image's top-left. Feeding v flipped, as
  // Blender's glTF exporter and the Khronos sample viewer do, makes the
  // bitangent cross(N, T) * w point towards decreasing glTF v, the image's up,
  // which is where glTF normal maps keep +Y. The tangent (towards +u) and the
  // groups are unchanged by the flip; only w changes sign.
  glm::dvec2 uv(uint32_t c) const {
    const glm::vec2 t = m_.corner_uv0[c];
    return glm::dvec2(double(t.x), 1.0 - double(t.y));
  }

  void triangulate() {
    for (uint32_t f = 0; f < m_.face_count(); ++f) {
      const uint32_t b = m_.face_begin[f], n = m_.face_size(f);
      if (n == 4) {
        // Float, as the reference compares them.
        auto d2 = [](glm::vec2 a, glm::vec2 b) { return glm::dot(a - b, a - b); };
        auto p2 = [](glm::vec3 a, glm::vec3 b) { return glm::dot(a - b, a - b); };
        const glm::vec2* t = m_.corner_uv0.data() + b;
        const float t02 = d2(t[2], t[0]), t13 = d2(t[3], t[1]);
        bool diag02;
        if (t02 < t13) {
          diag02 = true;
        } else if (t13 < t02) {
          diag02 = false;
        } else {
          const uint32_t* v = m_.corner_vertex.data() + b;
          diag02 = !(p2(m_.positions[v[3]], m_.positions[v[1]]) <
                     p2(m_.positions[v[2]], m_.positions[v[0]]));
        }
        if (diag02) {
          add_tri(f, b, b + 1, b + 2);
          add_tri(f, b, b + 2, b + 3);
        } else {
          add_tri(f, b, b + 1, b + 3);
          add_tri(f, b + 1, b + 2, b + 3);
        }
      } else {
        for (uint32_t i = 1; i + 1 < n; ++i) add_tri(f, b, b + i, b + i + 1);
      }
    }
  }

  void add_tri(uint32_t f, uint32_t a, uint32_t b, uint32_t c) {
    Tri t;
    t.corner = {a, b, c};
    t.face = f;
    tris_.push_back(t);
  }

  // Welded vertex per corner: the lowest corner with the same position,
  // normal and UV (-0 == 0).
  void weld() {
    const size_t nc = m_.corner_count();
    auto key = [&](uint32_t c) {
      const glm::vec3 p = m_.positions[m_.corner_vertex[c]] + glm::vec3(0.0f);
      const glm::vec3 n = m_.corner_normal[c] + glm::vec3(0.0f);
      const glm::vec2 t = m_.corner_uv0[c] + glm::vec2(0.0f);
      return std::array<float, 8>{p.x, p.y, p.z, n.x, n.y, n.z, t.x, t.y};
    };
    std::vector<uint32_t> order(nc);
    std::iota(order.begin(), order.end(), 0u);
    std::sort(order.begin(), order.end(), [&](uint32_t a, uint32_t b) {
      const auto ka = key(a), kb = key(b);
      return ka != kb ? ka < kb : a < b;
    });
    welded_.assign(nc, kInvalid);
    for (size_t i = 0; i < nc; ++i)
      welded_[order[i]] =
          (i > 0 && key(order[i - 1]) == key(order[i])) ? welded_[order[i - 1]] : order[i];
  }

  uint32_t w(const Tri& t, int i) const { return welded_[t.corner[size_t(i)]]; }

  void init_triangles() {
    for (Tri& t : tris_) {
      t.degenerate = w(t, 0) == w(t, 1) || w(t, 1) == w(t, 2) || w(t, 0) == w(t, 2);
      const glm::dvec3 v1 = pos(t.corner[0]), v2 = pos(t.corner[1]), v3 = pos(t.corner[2]);
      const glm::dvec2 t1 = uv(t.corner[0]), t2 = uv(t.corner[1]), t3 = uv(t.corner[2]);
      const double t21x = t2.x - t1.x, t21y = t2.y - t1.y, t31x = t3.x - t1.x, t31y = t3.y - t1.y;
      const glm::dvec3 d1 = v2 - v1, d2 = v3 - v1;
      const double area2 = t21x * t31y - t21y * t31x;
      const glm::dvec3 os = t31y * d1 - t21y * d2;
      const glm::dvec3 ot = -t31x * d1 + t21x * d2;
      t.orient = area2 > 0;
      if (not_zero(area2)) {
        const double abs_area = std::abs(area2), len_os = glm::length(os), len_ot = glm::length(ot);
        const double s = t.orient ? 1.0 : -1.0;
        if (not_zero(len_os)) t.os = os * (s / len_os);
        if (not_zero(len_ot)) t.ot = ot * (s / len_ot);
        if (not_zero(len_os / abs_area) && not_zero(len_ot / abs_area)) t.any = false;
      }
    }
    // The two triangles of a quad must agree on orientation: the one with the
    // larger UV area (or the only usable one) decides.
    for (size_t i = 0; i + 1 < tris_.size(); ++i) {
      Tri &a = tris_[i], &b = tris_[i + 1];
      if (a.face != b.face || m_.face_size(a.face) != 4) continue;
      if (!a.degenerate && !b.degenerate && a.orient != b.orient) {
        const bool first = b.any || uv_area(a) >= uv_area(b);
        (first ? b : a).orient = (first ? a : b).orient;
      }
      ++i;
    }
  }

  double uv_area(const Tri& t) const {
    const glm::dvec2 a = uv(t.corner[1]) - uv(t.corner[0]), b = uv(t.corner[2]) - uv(t.corner[0]);
    return std::abs(a.x * b.y - a.y * b.x) * 0.5;
  }

  // Pairs each edge (a, b) with the first unpaired edge (b, a) in (a, b,
  // triangle, edge) order.
  void build_neighbors() {
    struct Edge {
      uint32_t a, b, tri, i;
    };
    std::vector<Edge> edges;
    for (uint32_t t = 0; t < tris_.size(); ++t) {
      if (tris_[t].degenerate) continue;
      for (uint32_t i = 0; i < 3; ++i)
        edges.push_back({w(tris_[t], int(i)), w(tris_[t], int((i + 1) % 3)), t, i});
    }
    auto less = [](const Edge& x, const Edge& y) {
      if (x.a != y.a) return x.a < y.a;
      if (x.b != y.b) return x.b < y.b;
      if (x.tri != y.tri) return x.tri < y.tri;
      return x.i < y.i;
    };
    std::sort(edges.begin(), edges.end(), less);
    for (const Edge& e : edges) {
      if (tris_[e.tri].neighbor[e.i] != kInvalid) continue;
      auto it = std::lower_bound(edges.begin(), edges.end(), Edge{e.b, e.a, 0, 0}, less);
      for (; it != edges.end() && it->a == e.b && it->b == e.a; ++it) {
        if (tris_[it->tri].neighbor[it->i] != kInvalid || it->tri == e.tri) continue;
        tris_[e.tri].neighbor[e.i] = it->tri;
        tris_[it->tri].neighbor[it->i] = e.tri;
        break;
      }
    }
  }

  int slot_of(const Tri& t, uint32_t vertex) const {
    for (int i = 0; i < 3; ++i)
      if (w(t, i) == vertex) return i;
    return -1;
  }

  bool assign(uint32_t ti, uint32_t g) {
    Tri& t = tris_[ti];
    Group& group = groups_[g];
    const int i = slot_of(t, group.vertex);
    if (i < 0) return false;
    if (t.group[size_t(i)] == g) return true;
    if (t.group[size_t(i)] != kInvalid) return false;
    // The first group to reach a triangle without orientation decides it
    // (the reference's one order dependency).
    if (t.any && t.group[0] == kInvalid && t.group[1] == kInvalid && t.group[2] == kInvalid)
      t.orient = group.orient;
    if (t.orient != group.orient) return false;
    group.tris.push_back(ti);
    t.group[size_t(i)] = g;
    const uint32_t left = t.neighbor[size_t(i)], right = t.neighbor[size_t(i > 0 ? i - 1 : 2)];
    if (left != kInvalid) assign(left, g);
    if (right != kInvalid) assign(right, g);
    return true;
  }

  // Only triangles with usable UV derivatives start groups, as in the
  // reference: one without them would give its neighbours a made-up
  // orientation. It joins a group that reaches it, or none.
  void build_groups() {
    for (uint32_t ti = 0; ti < tris_.size(); ++ti) {
      if (tris_[ti].degenerate || tris_[ti].any) continue;
      for (size_t i = 0; i < 3; ++i) {
        if (tris_[ti].group[i] != kInvalid) continue;
        const uint32_t g = uint32_t(groups_.size());
        groups_.push_back(Group{w(tris_[ti], int(i)), tris_[ti].orient, {ti}});
        tris_[ti].group[i] = g;
        const uint32_t left = tris_[ti].neighbor[i], right = tris_[ti].neighbor[i > 0 ? i - 1 : 2];
        if (left != kInvalid) assign(left, g);
        if (right != kInvalid) assign(right, g);
      }
    }
  }

  glm::dvec3 group_tangent(const Group& g) const {
    glm::dvec3 sum(0.0);
    for (uint32_t ti : g.tris) {
      const Tri& t = tris_[ti];
      if (t.any) continue;
      const int i = slot_of(t, g.vertex);
      const uint32_t c = t.corner[size_t(i)];
      const glm::dvec3 n = nrm(c);
      const glm::dvec3 os = normalize_or_keep(t.os - glm::dot(n, t.os) * n);
      const glm::dvec3 p0 = pos(t.corner[size_t(i > 0 ? i - 1 : 2)]), p1 = pos(c),
                       p2 = pos(t.corner[size_t(i < 2 ? i + 1 : 0)]);
      glm::dvec3 v1 = p0 - p1, v2 = p2 - p1;
      v1 = normalize_or_keep(v1 - glm::dot(n, v1) * n);
      v2 = normalize_or_keep(v2 - glm::dot(n, v2) * n);
      const double angle = std::acos(std::clamp(glm::dot(v1, v2), -1.0, 1.0));
      sum += angle * os;
    }
    return normalize_or_keep(sum);
  }

  std::vector<glm::vec4> evaluate() const {
    const size_t nc = m_.corner_count();
    std::vector<glm::dvec3> tangent(nc, glm::dvec3(0.0));
    std::vector<uint32_t> group_of(nc, kInvalid);
    std::vector<bool> sign(nc, true), averaged(nc, false);
    std::vector<glm::dvec3> group_t(groups_.size());
    for (size_t g = 0; g < groups_.size(); ++g) group_t[g] = group_tangent(groups_[g]);
    for (const Tri& t : tris_) {
      if (t.degenerate) continue;
      for (size_t i = 0; i < 3; ++i) {
        const uint32_t c = t.corner[i], g = t.group[i];
        if (g == kInvalid) continue;  // a triangle without UV derivatives no group reached
        if (group_of[c] == kInvalid) {
          group_of[c] = g;
          tangent[c] = group_t[g];
          sign[c] = groups_[g].orient;
        } else if (group_of[c] != g && !averaged[c]) {
          // A corner split across two groups (a quad's diagonal corner).
          if (tangent[c] != group_t[g]) tangent[c] = normalize_or_keep(tangent[c] + group_t[g]);
          sign[c] = groups_[g].orient;
          averaged[c] = true;
        }
      }
    }
    // Corners no group reached (of degenerate triangles, or of triangles
    // without UV derivatives next to none with them): another corner on
    // their welded vertex, else a fallback.
    std::vector<uint32_t> donor(nc, kInvalid);
    for (uint32_t c = 0; c < nc; ++c)
      if (group_of[c] != kInvalid && donor[welded_[c]] == kInvalid) donor[welded_[c]] = c;
    std::vector<glm::vec4> out(nc);
    for (uint32_t c = 0; c < nc; ++c) {
      glm::dvec3 t = tangent[c];
      bool s = sign[c];
      if (group_of[c] == kInvalid && donor[welded_[c]] != kInvalid) {
        t = tangent[donor[welded_[c]]];
        s = sign[donor[welded_[c]]];
      }
      if (!not_zero(t)) {
        const glm::dvec3 n = nrm(c);
        const glm::dvec3 a = std::abs(n.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
        t = normalize_or_keep(a - glm::dot(n, a) * n);
        s = true;
      }
      out[c] = glm::vec4(glm::vec3(t), s ? 1.0f : -1.0f);
    }
    return out;
  }

  const Mesh& m_;
  std::vector<Tri> tris_;
  std::vector<uint32_t> welded_;
  std::vector<Group> groups_;
};

}  // namespace

std::vector<glm::vec4> mikktspace_tangents(const Mesh& mesh) {
  if (mesh.corner_normal.size() != mesh.corner_count() ||
      mesh.corner_uv0.size() != mesh.corner_count())
    throw std::invalid_argument("tangents need corner normals and UVs");
  return Generator(mesh).run();
}

}  // namespace kiln
