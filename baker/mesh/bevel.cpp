#include "baker/mesh/bevel.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <type_traits>

#include <glm/glm.hpp>

#include "baker/mesh/face_geometry.h"
#include "baker/mesh/normals.h"
#include "baker/mesh/select.h"

namespace kiln {
namespace {

// Below this sine two edges at a corner count as parallel: no offset point.
constexpr double kMinSine = 1e-4;

// A corner of a new face: its vertex, and its attributes as the mix
// (1 - t) * a + t * b of two original corners' (moved) attributes; a ==
// kInvalid marks a patch centre, which takes the mean of its face's others.
struct NewCorner {
  uint32_t vertex;
  uint32_t a, b;
  float t;
};

std::string vertex_name(uint32_t v) {
  return "vertex " + std::to_string(v);
}

// Point on the rational quadratic Bezier from l to r with control k, weighted
// so that it is a circular arc when |k - l| == |k - r|.
glm::dvec3 arc_point(glm::dvec3 l, glm::dvec3 k, glm::dvec3 r, double t) {
  const glm::dvec3 a = l - k, b = r - k;
  const double la = glm::length(a), lb = glm::length(b);
  double w = 1.0;
  if (la > 0.0 && lb > 0.0) {
    const double beta = std::acos(std::clamp(glm::dot(a, b) / (la * lb), -1.0, 1.0));
    w = std::sin(0.5 * beta);
  }
  const double b0 = (1 - t) * (1 - t), b1 = 2 * t * (1 - t) * w, b2 = t * t;
  return (b0 * l + b1 * k + b2 * r) / (b0 + b1 + b2);
}

// Centre and radius of the circle tangent to k->l at l and k->r at r (legs
// averaged when unequal); false when l, k, r are collinear.
bool arc_circle(glm::dvec3 l, glm::dvec3 k, glm::dvec3 r, glm::dvec3& centre, double& radius) {
  const glm::dvec3 m = 0.5 * (l + r) - k;
  const double mm = glm::dot(m, m);
  const double leg = 0.5 * (glm::length(l - k) + glm::length(r - k));
  if (mm <= 1e-24 * leg * leg || leg == 0.0) return false;
  centre = k + m * (leg * leg / mm);
  radius = 0.5 * (glm::length(centre - l) + glm::length(centre - r));
  return true;
}

}  // namespace

std::vector<uint8_t> edges_between_vertices(const Mesh& mesh, const Adjacency& adj,
                                            const std::vector<uint8_t>& vertex_mask) {
  std::vector<uint8_t> mask(adj.edge_count(), 0);
  for (uint32_t e = 0; e < adj.edge_count(); ++e) {
    uint32_t a, b;
    edge_vertices(mesh, adj, e, a, b);
    mask[e] = vertex_mask[a] && vertex_mask[b];
  }
  return mask;
}

std::vector<uint8_t> edges_sharper_than(const Mesh& mesh, const Adjacency& adj, float degrees) {
  std::vector<uint8_t> mask(adj.edge_count(), 0);
  const double cos_limit = std::cos(glm::radians(double(degrees)));
  for (uint32_t e = 0; e < adj.edge_count(); ++e) {
    const uint32_t c = adj.edge_corner[e], o = adj.opposite[c];
    if (o == kInvalid) continue;
    const glm::dvec3 n1 = glm::dvec3(face_normal(mesh, adj.corner_face[c]));
    const glm::dvec3 n2 = glm::dvec3(face_normal(mesh, adj.corner_face[o]));
    mask[e] = glm::dot(n1, n2) < cos_limit;
  }
  return mask;
}

size_t bevel_edges(Mesh& mesh, const std::vector<uint8_t>& edge_mask, const BevelOptions& o) {
  if (!(o.width >= 0.0f) || !std::isfinite(o.width))
    throw BevelError("width", "width must be finite and not negative");
  if (o.segments < 1 || o.segments > kMaxBevelSegments)
    throw BevelError("segments", "segments must be in [1, " + std::to_string(kMaxBevelSegments) +
                                     "], found " + std::to_string(o.segments));
  const Adjacency adj = build_adjacency(mesh);
  if (edge_mask.size() != adj.edge_count())
    throw std::invalid_argument("bevel_edges: edge_mask needs one entry per edge");
  if (o.width == 0.0f ||
      std::none_of(edge_mask.begin(), edge_mask.end(), [](uint8_t x) { return x != 0; }))
    return 0;

  const size_t nv = mesh.vertex_count(), nf = mesh.face_count(), nc = mesh.corner_count();
  const uint32_t n = uint32_t(o.segments);
  const double width = o.width;
  auto pos = [&](uint32_t v) { return glm::dvec3(mesh.positions[v]); };
  auto corner_pos = [&](uint32_t c) { return pos(mesh.corner_vertex[c]); };

  // Bevelled edges must have two faces; count them per vertex.
  std::vector<uint32_t> bevelled_at(nv, 0);
  size_t bevelled = 0;
  for (uint32_t e = 0; e < adj.edge_count(); ++e) {
    if (!edge_mask[e]) continue;
    uint32_t a, b;
    edge_vertices(mesh, adj, e, a, b);
    if (adj.opposite[adj.edge_corner[e]] == kInvalid)
      throw BevelError("", "cannot bevel the edge between vertices " + std::to_string(a) + " and " +
                               std::to_string(b) +
                               ": it needs exactly two faces with opposite windings");
    ++bevelled_at[a];
    ++bevelled_at[b];
    ++bevelled;
  }
  std::vector<uint32_t> corners_at(nv, 0);
  for (uint32_t v : mesh.corner_vertex) ++corners_at[v];

  // Size cap, before allocating the result.
  uint64_t new_faces = uint64_t(bevelled) * n, new_corners = uint64_t(bevelled) * n * 4;
  for (size_t v = 0; v < nv; ++v)
    if (bevelled_at[v] >= 3) {
      new_faces += n == 1 ? 1 : uint64_t(bevelled_at[v]) * n;
      new_corners += n == 1 ? bevelled_at[v] : uint64_t(bevelled_at[v]) * n * 3;
    }
  if (nf + new_faces > kMaxBevelFaces || nc + new_corners > UINT32_MAX / 2)
    throw BevelError("segments", "the bevel would make " + std::to_string(nf + new_faces) +
                                     " faces, more than the " + std::to_string(kMaxBevelFaces) +
                                     " allowed");

  // New vertices: each vertex in order, then its sectors, profiles and
  // patch centre, so numbering follows the input.
  std::vector<glm::dvec3> out_pos;
  out_pos.reserve(nv + bevelled * 2 * n);
  std::vector<uint32_t> corner_new(nc, kInvalid);
  std::vector<uint32_t> single(nv, kInvalid);  // the one new vertex of a vertex with < 2
  // Per bevelled edge end (2 * e + end; end 0 at the vertex of
  // adj.edge_corner[e]): the profile's first id in profile_ids, running from
  // the side of the edge's first face (L) to the other (R).
  std::vector<uint32_t> profile_at(2 * size_t(adj.edge_count()), kInvalid);
  std::vector<uint32_t> profile_ids;
  std::vector<std::vector<NewCorner>> patches;
  std::vector<uint32_t> patch_material;

  std::vector<uint32_t> fan;
  std::vector<uint32_t> sector_of;  // per fan position: its sector's new vertex
  std::vector<uint32_t> fan_profile;
  for (uint32_t v = 0; v < nv; ++v) {
    const uint32_t nb = bevelled_at[v];
    if (nb < 2) {
      single[v] = uint32_t(out_pos.size());
      out_pos.push_back(pos(v));
      continue;
    }
    // The fan of outgoing half-edges, counter-clockwise seen from outside;
    // fan[i]'s edge lies between the faces of fan[i - 1] and fan[i].
    fan.clear();
    const uint32_t start = adj.vertex_corner[v];
    uint32_t h = start;
    do {
      fan.push_back(h);
      h = adj.opposite[prev_corner(mesh, adj, h)];
    } while (h != kInvalid && h != start && fan.size() <= corners_at[v]);
    if (h != start || fan.size() != corners_at[v])
      throw BevelError("", "cannot bevel at " + vertex_name(v) +
                               ": its faces do not form one closed fan (open or non-manifold)");
    const size_t d = fan.size();
    auto bev = [&](size_t i) { return edge_mask[adj.corner_edge[fan[i % d]]] != 0; };
    size_t first = 0;
    while (!bev(first)) ++first;
    // Sectors: from each bevelled position up to the next.
    sector_of.assign(d, kInvalid);
    for (size_t s = first; s < first + d;) {
      size_t k = 1;
      while (!bev(s + k)) ++k;
      const uint32_t c0 = fan[s % d];
      glm::dvec3 p;
      if (k == 1) {
        // Width from both edges of the face: along their unit directions by
        // width / sin(angle).
        const glm::dvec3 a = glm::normalize(corner_pos(next_corner(mesh, adj, c0)) - pos(v));
        const glm::dvec3 b = glm::normalize(corner_pos(prev_corner(mesh, adj, c0)) - pos(v));
        const double sine = glm::length(glm::cross(a, b));
        if (!(sine > kMinSine))
          throw BevelError("edges", "cannot bevel at " + vertex_name(v) +
                                        ": two bevelled edges of face " +
                                        std::to_string(adj.corner_face[c0]) + " are in line");
        p = pos(v) + (width / sine) * (a + b);
      } else if (k == 2) {
        // Slide along the unbevelled edge between the two faces.
        const uint32_t c1 = fan[(s + 1) % d];
        const glm::dvec3 u = glm::normalize(corner_pos(next_corner(mesh, adj, c1)) - pos(v));
        const glm::dvec3 a = glm::normalize(corner_pos(next_corner(mesh, adj, c0)) - pos(v));
        const glm::dvec3 b = glm::normalize(corner_pos(prev_corner(mesh, adj, c1)) - pos(v));
        const double sa = glm::length(glm::cross(a, u)), sb = glm::length(glm::cross(b, u));
        if (!(sa > kMinSine) || !(sb > kMinSine))
          throw BevelError("edges", "cannot bevel at " + vertex_name(v) +
                                        ": a bevelled edge is in line with an unbevelled one");
        p = pos(v) + 0.5 * (width / sa + width / sb) * u;
      } else {
        throw BevelError("edges", "cannot bevel at " + vertex_name(v) + ": " + std::to_string(k) +
                                      " faces lie between two of its bevelled edges; at most "
                                      "two (one unbevelled edge between them) keep faces flat");
      }
      const uint32_t id = uint32_t(out_pos.size());
      out_pos.push_back(p);
      for (size_t i = s; i < s + k; ++i) sector_of[i % d] = id;
      s += k;
    }
    for (size_t i = 0; i < d; ++i) corner_new[fan[i]] = sector_of[i];

    // Profiles, in fan order from the sector before each bevelled edge to
    // the one after. Two bevelled edges share one profile (reversed), with
    // the vertex as control point; with more, each edge's own profile bends
    // about the edge line.
    fan_profile.clear();  // per bevelled position, n + 1 ids in fan order
    std::vector<size_t> positions;
    for (size_t i = 0; i < d; ++i)
      if (bev(i)) positions.push_back(i);
    std::vector<glm::dvec3> arc_centres;
    std::vector<double> arc_radii;
    for (size_t j = 0; j < positions.size(); ++j) {
      const size_t i = positions[j];
      const uint32_t from = sector_of[(i + d - 1) % d], to = sector_of[i];
      const size_t at = fan_profile.size();
      if (nb == 2 && j == 1) {
        // Shares the first edge's profile, which runs the other way.
        for (uint32_t k = 0; k <= n; ++k) fan_profile.push_back(fan_profile[n - k]);
      } else {
        const glm::dvec3 l = out_pos[from], r = out_pos[to];
        glm::dvec3 control = pos(v);
        if (nb >= 3) {
          const glm::dvec3 dir =
              glm::normalize(corner_pos(next_corner(mesh, adj, fan[i])) - pos(v));
          control = pos(v) + glm::dot(0.5 * (l + r) - pos(v), dir) * dir;
          glm::dvec3 centre;
          double radius;
          if (arc_circle(l, control, r, centre, radius)) {
            arc_centres.push_back(centre);
            arc_radii.push_back(radius);
          }
        }
        fan_profile.push_back(from);
        for (uint32_t k = 1; k < n; ++k) {
          fan_profile.push_back(uint32_t(out_pos.size()));
          out_pos.push_back(arc_point(l, control, r, double(k) / double(n)));
        }
        fan_profile.push_back(to);
      }
      // Stored from L (the edge's first face) to R: at end 0 the edge's
      // first corner is fan[i], so L is the sector after it: reverse.
      const uint32_t e = adj.corner_edge[fan[i]];
      const uint32_t end = fan[i] == adj.edge_corner[e] ? 0 : 1;
      profile_at[2 * size_t(e) + end] = uint32_t(profile_ids.size());
      for (uint32_t k = 0; k <= n; ++k)
        profile_ids.push_back(end == 1 ? fan_profile[at + k] : fan_profile[at + n - k]);
    }

    if (nb >= 3) {
      // The corner patch runs through the profiles in fan order.
      std::vector<NewCorner> ring;
      for (size_t j = 0; j < positions.size(); ++j) {
        const size_t i = positions[j];
        const uint32_t ca = fan[(i + d - 1) % d], cb = fan[i];
        for (uint32_t k = 0; k < n; ++k)
          ring.push_back({fan_profile[j * (n + 1) + k], ca, cb, float(k) / float(n)});
      }
      const uint32_t material = mesh.face_material[adj.corner_face[fan[positions[0]]]];
      if (n == 1) {
        patches.push_back(ring);
        patch_material.push_back(material);
      } else {
        glm::dvec3 centre(0.0);
        if (arc_centres.size() == positions.size()) {
          glm::dvec3 mean(0.0);
          double radius = 0.0;
          for (size_t j = 0; j < arc_centres.size(); ++j) {
            mean += arc_centres[j];
            radius += arc_radii[j];
          }
          mean /= double(arc_centres.size());
          radius /= double(arc_centres.size());
          const glm::dvec3 out = pos(v) - mean;
          centre = glm::length(out) > 0.0 ? mean + radius * glm::normalize(out) : pos(v);
        } else {
          for (const NewCorner& c : ring) centre += out_pos[c.vertex];
          centre /= double(ring.size());
        }
        const uint32_t cid = uint32_t(out_pos.size());
        out_pos.push_back(centre);
        for (size_t m = 0; m < ring.size(); ++m) {
          patches.push_back(
              {{cid, kInvalid, kInvalid, 0.0f}, ring[m], ring[(m + 1) % ring.size()]});
          patch_material.push_back(material);
        }
      }
    }
  }
  for (uint32_t c = 0; c < nc; ++c)
    if (corner_new[c] == kInvalid) corner_new[c] = single[mesh.corner_vertex[c]];

  // Every face edge must keep its direction: otherwise the width overlaps
  // another bevel or runs past the edge's far end.
  for (uint32_t c = 0; c < nc; ++c) {
    const uint32_t cn = next_corner(mesh, adj, c);
    const glm::dvec3 before = corner_pos(cn) - corner_pos(c);
    const glm::dvec3 after = out_pos[corner_new[cn]] - out_pos[corner_new[c]];
    if (!(glm::dot(before, after) > 1e-6 * glm::dot(before, before)))
      throw BevelError("width", "width " + std::to_string(o.width) +
                                    " is too large: the bevels at vertices " +
                                    std::to_string(mesh.corner_vertex[c]) + " and " +
                                    std::to_string(mesh.corner_vertex[cn]) +
                                    " overlap along their edge (length " +
                                    std::to_string(glm::length(before)) + ")");
  }

  // Moved corners re-interpolate their attributes in the face's plane:
  // p - v = s * (prev - v) + t * (next - v).
  std::vector<glm::dvec2> mix(nc, glm::dvec2(0.0));
  for (uint32_t c = 0; c < nc; ++c) {
    const glm::dvec3 r = out_pos[corner_new[c]] - corner_pos(c);
    if (r == glm::dvec3(0.0)) continue;
    const glm::dvec3 d1 = corner_pos(prev_corner(mesh, adj, c)) - corner_pos(c);
    const glm::dvec3 d2 = corner_pos(next_corner(mesh, adj, c)) - corner_pos(c);
    const double a11 = glm::dot(d1, d1), a12 = glm::dot(d1, d2), a22 = glm::dot(d2, d2);
    const double det = a11 * a22 - a12 * a12;
    if (!(std::abs(det) > 1e-18 * a11 * a22)) continue;
    const double r1 = glm::dot(d1, r), r2 = glm::dot(d2, r);
    mix[c] = glm::dvec2((r1 * a22 - r2 * a12) / det, (r2 * a11 - r1 * a12) / det);
  }
  auto remix = [&](auto& arr) {
    if (arr.empty()) return;
    auto old = arr;
    for (uint32_t c = 0; c < nc; ++c) {
      const auto base = old[c];
      const auto dp = old[prev_corner(mesh, adj, c)] - base;
      const auto dn = old[next_corner(mesh, adj, c)] - base;
      arr[c] = base + float(mix[c].x) * dp + float(mix[c].y) * dn;
    }
  };
  remix(mesh.corner_uv0);
  remix(mesh.corner_uv1);
  remix(mesh.corner_color);

  // Creases follow unbevelled edges onto their new end vertices.
  std::vector<EdgeCrease> creases;
  if (!mesh.creases.empty()) {
    const std::vector<float> weight = edge_crease_weights(mesh, adj);
    for (uint32_t e = 0; e < adj.edge_count(); ++e) {
      if (edge_mask[e] || weight[e] <= 0.0f) continue;
      const uint32_t c = adj.edge_corner[e];
      const uint32_t a = corner_new[c], b = corner_new[next_corner(mesh, adj, c)];
      creases.push_back({std::min(a, b), std::max(a, b), weight[e]});
    }
    std::sort(creases.begin(), creases.end(), [](const EdgeCrease& x, const EdgeCrease& y) {
      return x.a != y.a ? x.a < y.a : x.b != y.b ? x.b < y.b : x.weight > y.weight;
    });
    // Two edges landing on one pair keep the higher weight (sorted first).
    creases.erase(std::unique(creases.begin(), creases.end(),
                              [](const EdgeCrease& x, const EdgeCrease& y) {
                                return x.a == y.a && x.b == y.b;
                              }),
                  creases.end());
  }

  // Assemble: original faces on their new corners, then strips, then patches.
  mesh.positions.resize(out_pos.size());
  for (size_t v = 0; v < out_pos.size(); ++v) mesh.positions[v] = glm::vec3(out_pos[v]);
  mesh.corner_vertex = corner_new;
  const bool has_uv0 = !mesh.corner_uv0.empty(), has_uv1 = !mesh.corner_uv1.empty();
  const bool has_col = !mesh.corner_color.empty();
  mesh.face_selected.assign(nf, 0);
  auto add_face = [&](const std::vector<NewCorner>& corners, uint32_t material) {
    const size_t first = mesh.corner_vertex.size();
    for (const NewCorner& c : corners) mesh.corner_vertex.push_back(c.vertex);
    auto push = [&](auto& arr) {
      for (const NewCorner& c : corners)
        if (c.a != kInvalid)
          arr.push_back(arr[c.a] + c.t * (arr[c.b] - arr[c.a]));
        else
          arr.push_back(arr[0]);  // placeholder, set to the mean below
      using T = std::decay_t<decltype(arr[0])>;
      for (size_t i = 0; i < corners.size(); ++i) {
        if (corners[i].a != kInvalid) continue;
        T sum(0.0f);
        for (size_t j = 0; j < corners.size(); ++j)
          if (j != i) sum += arr[first + j];
        arr[first + i] = sum / float(corners.size() - 1);
      }
    };
    if (has_uv0) push(mesh.corner_uv0);
    if (has_uv1) push(mesh.corner_uv1);
    if (has_col) push(mesh.corner_color);
    mesh.face_begin.push_back(uint32_t(mesh.corner_vertex.size()));
    mesh.face_material.push_back(material);
    mesh.face_selected.push_back(1);
  };

  size_t added = 0;
  std::vector<NewCorner> face;
  for (uint32_t e = 0; e < adj.edge_count(); ++e) {
    if (!edge_mask[e]) continue;
    const uint32_t h = adj.edge_corner[e], op = adj.opposite[h];
    // Profile ids from L to R at each end; a vertex with fewer than two
    // bevelled edges is a single point.
    auto prof = [&](uint32_t end, uint32_t k) {
      const uint32_t at = profile_at[2 * size_t(e) + end];
      if (at != kInvalid) return profile_ids[at + k];
      return corner_new[end == 0 ? h : next_corner(mesh, adj, h)];
    };
    // Attribute sources: L's and R's corners at each end.
    const uint32_t l0 = h, r0 = next_corner(mesh, adj, op);
    const uint32_t l1 = next_corner(mesh, adj, h), r1 = op;
    for (uint32_t k = 0; k < n; ++k) {
      const float t0 = float(k) / float(n), t1 = float(k + 1) / float(n);
      const NewCorner p1k{prof(1, k), l1, r1, t0}, p0k{prof(0, k), l0, r0, t0};
      const NewCorner p0n{prof(0, k + 1), l0, r0, t1}, p1n{prof(1, k + 1), l1, r1, t1};
      // An end with a single point narrows the strip to triangles there.
      const bool single0 = p0k.vertex == p0n.vertex, single1 = p1k.vertex == p1n.vertex;
      if (single0 && single1) continue;
      if (single0)
        face = {p1k, p0k, p1n};
      else if (single1)
        face = {p1k, p0k, p0n};
      else
        face = {p1k, p0k, p0n, p1n};
      add_face(face, mesh.face_material[adj.corner_face[h]]);
      ++added;
    }
  }
  for (size_t p = 0; p < patches.size(); ++p) {
    add_face(patches[p], patch_material[p]);
    ++added;
  }

  mesh.corner_tangent.clear();
  mesh.creases = std::move(creases);
  mesh.vertex_selected.assign(mesh.vertex_count(), 0);
  sync_selection_from_faces(mesh);
  if (!mesh.corner_normal.empty()) {
    NormalOptions no;
    no.smoothing_angle_degrees = 30.0f;
    mesh.corner_normal = smooth_corner_normals(mesh, build_adjacency(mesh), no);
  }
  return added;
}

}  // namespace kiln
