// Mesh core: validation, adjacency, walker and compaction.
#include <algorithm>
#include <cmath>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "baker/mesh/adjacency.h"
#include "baker/mesh/compact.h"
#include "baker/mesh/mesh.h"
#include "baker/mesh/primitives.h"
#include "baker/mesh/validate.h"
#include "baker/mesh/walker.h"
#include "support/threads.h"

namespace {

using kiln::Adjacency;
using kiln::kInvalid;
using kiln::Mesh;
using kiln::Walker;

// An nx x ny grid of unit quads in the XY plane (front +Z), vertex (i, j) at
// index j * (nx + 1) + i, with UVs.
Mesh grid(int nx, int ny) {
  Mesh m;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) m.positions.push_back(glm::vec3(float(i), float(j), 0.0f));
  auto at = [&](int i, int j) { return uint32_t(j * (nx + 1) + i); };
  auto uv = [&](int i, int j) { return glm::vec2(float(i) / float(nx), float(j) / float(ny)); };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i)
      m.add_face({at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)}, {},
                 {uv(i, j), uv(i + 1, j), uv(i + 1, j + 1), uv(i, j + 1)});
  return m;
}

Mesh with_positions(std::vector<glm::vec3> p) {
  Mesh m;
  m.positions = std::move(p);
  return m;
}

// The unit cube as 8 shared vertices and 6 outward quads.
Mesh cube() {
  Mesh m = with_positions(
      {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}});
  m.add_face({0, 3, 2, 1}, {}, {});
  m.add_face({4, 5, 6, 7}, {}, {});
  m.add_face({0, 1, 5, 4}, {}, {});
  m.add_face({2, 3, 7, 6}, {}, {});
  m.add_face({1, 2, 6, 5}, {}, {});
  m.add_face({0, 4, 7, 3}, {}, {});
  return m;
}

TEST(MeshValidate, SingleQuadHasFourBoundaryEdges) {
  Mesh m = with_positions({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}});
  m.add_face({0, 1, 2, 3}, {}, {});
  const kiln::MeshValidation v = kiln::validate_mesh(m);
  EXPECT_EQ(v.edges, 4u);
  EXPECT_EQ(v.boundary_edges, 4u);
  EXPECT_EQ(v.nonmanifold_edges, 0u);
  EXPECT_EQ(v.nonmanifold_vertices, 0u);
  EXPECT_EQ(v.degenerate_faces, 0u);
  EXPECT_FALSE(v.closed_manifold());
  EXPECT_EQ(v.euler_characteristic(), 1);
}

TEST(MeshValidate, CubeAndSphereAreClosedWithEulerTwo) {
  for (const Mesh& m : {cube(), kiln::make_sphere(1.0f, 12, 7), kiln::make_sphere(1.0f, 3, 2)}) {
    const kiln::MeshValidation v = kiln::validate_mesh(m);
    EXPECT_TRUE(v.closed_manifold()) << v.summary();
    EXPECT_EQ(v.euler_characteristic(), 2) << v.summary();
  }
  const kiln::MeshValidation box = kiln::validate_mesh(cube());
  EXPECT_EQ(box.vertices, 8u);
  EXPECT_EQ(box.edges, 12u);
  EXPECT_EQ(box.faces, 6u);
}

TEST(MeshValidate, ThreeFacesOnOneEdgeIsNonManifold) {
  Mesh m = with_positions({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}});
  m.add_face({0, 1, 2}, {}, {});
  m.add_face({1, 0, 3}, {}, {});
  m.add_face({1, 0, 4}, {}, {});
  const kiln::MeshValidation v = kiln::validate_mesh(m);
  EXPECT_EQ(v.nonmanifold_edges, 1u) << v.summary();
  EXPECT_EQ(v.boundary_edges, 6u) << v.summary();
  // Around both ends of the fin edge the three faces are separate fans.
  EXPECT_EQ(v.nonmanifold_vertices, 2u) << v.summary();
  EXPECT_FALSE(v.closed_manifold());
}

TEST(MeshValidate, EdgeUsedTwiceInTheSameDirectionIsNonManifold) {
  Mesh m = with_positions({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}});
  m.add_face({0, 1, 2}, {}, {});
  m.add_face({0, 1, 3}, {}, {});  // flipped: uses 0->1 again
  const kiln::MeshValidation v = kiln::validate_mesh(m);
  EXPECT_EQ(v.nonmanifold_edges, 1u) << v.summary();
  EXPECT_EQ(v.boundary_edges, 4u) << v.summary();
}

TEST(MeshValidate, BowtieVertexIsNonManifold) {
  Mesh m = with_positions({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-1, 0, 0}, {-1, -1, 0}});
  m.add_face({0, 1, 2}, {}, {});
  m.add_face({0, 3, 4}, {}, {});
  const kiln::MeshValidation v = kiln::validate_mesh(m);
  EXPECT_EQ(v.nonmanifold_vertices, 1u) << v.summary();
  EXPECT_EQ(v.nonmanifold_edges, 0u) << v.summary();
  EXPECT_EQ(v.boundary_edges, 6u) << v.summary();
}

TEST(MeshValidate, CountsDegenerateFacesAndUnusedVertices) {
  Mesh m = with_positions({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}, {5, 5, 5}});
  m.add_face({0, 1, 2}, {}, {});     // fine
  m.add_face({0, 1, 3}, {}, {});     // collinear: no area
  m.add_face({0, 2, 0, 1}, {}, {});  // repeats vertex 0
  const kiln::MeshValidation v = kiln::validate_mesh(m);
  EXPECT_EQ(v.degenerate_faces, 2u) << v.summary();
  EXPECT_EQ(v.unused_vertices, 1u) << v.summary();
  EXPECT_FALSE(kiln::is_degenerate_face(m, 0));
  EXPECT_TRUE(kiln::is_degenerate_face(m, 1));
  EXPECT_TRUE(kiln::is_degenerate_face(m, 2));
  EXPECT_NE(v.summary().find("2 degenerate faces"), std::string::npos) << v.summary();
}

// A grid with holes, mixed face degrees, a fin (non-manifold edge), a flipped
// face and a dangling triangle: every case the adjacency distinguishes.
Mesh messy_mesh() {
  Mesh m = grid(7, 5);
  Mesh out;
  out.positions = m.positions;
  uint32_t seed = 12345;
  auto rnd = [&]() { return (seed = seed * 1664525u + 1013904223u) >> 16; };
  for (size_t f = 0; f < m.face_count(); ++f) {
    const uint32_t* v = m.corner_vertex.data() + m.face_begin[f];
    const uint32_t r = rnd() % 8;
    if (r == 0) continue;  // hole
    if (r == 1) {          // split into two triangles
      out.add_face({v[0], v[1], v[2]}, {}, {});
      out.add_face({v[0], v[2], v[3]}, {}, {});
    } else if (r == 2) {  // flipped
      out.add_face({v[3], v[2], v[1], v[0]}, {}, {});
    } else {
      out.add_face({v[0], v[1], v[2], v[3]}, {}, {});
    }
  }
  const uint32_t apex = uint32_t(out.positions.size());
  out.positions.push_back({3.5f, 2.5f, 1.0f});
  out.add_face({10, 11, apex}, {}, {});  // fin on edge 10-11
  out.add_face({11, 10, apex}, {}, {});
  out.positions.push_back({9, 9, 9});  // unused
  return out;
}

TEST(MeshAdjacency, MatchesBruteForceOnAMessyMesh) {
  const Mesh m = messy_mesh();
  ASSERT_EQ(kiln::mesh_consistency_error(m), "");
  const Adjacency adj = kiln::build_adjacency(m);
  const size_t nc = m.corner_count();
  auto ends = [&](uint32_t c, uint32_t& a, uint32_t& b) {
    const uint32_t f = adj.corner_face[c];
    a = m.corner_vertex[c];
    b = m.corner_vertex[c + 1 == m.face_begin[f + 1] ? m.face_begin[f] : c + 1];
  };
  for (size_t f = 0; f < m.face_count(); ++f)
    for (uint32_t c = m.face_begin[f]; c < m.face_begin[f + 1]; ++c)
      ASSERT_EQ(adj.corner_face[c], f);

  std::set<std::pair<uint32_t, uint32_t>> undirected;
  for (uint32_t c = 0; c < nc; ++c) {
    uint32_t a, b;
    ends(c, a, b);
    undirected.insert({std::min(a, b), std::max(a, b)});
    std::vector<uint32_t> same;  // every corner on the same undirected edge
    for (uint32_t d = 0; d < nc; ++d) {
      uint32_t x, y;
      ends(d, x, y);
      if (std::min(x, y) == std::min(a, b) && std::max(x, y) == std::max(a, b)) same.push_back(d);
    }
    uint32_t expected = kInvalid;
    if (same.size() == 2) {
      const uint32_t other = same[0] == c ? same[1] : same[0];
      uint32_t x, y;
      ends(other, x, y);
      if (x == b && y == a) expected = other;
    }
    EXPECT_EQ(adj.opposite[c], expected) << "corner " << c;
    EXPECT_EQ(adj.edge_uses[adj.corner_edge[c]], same.size());
    EXPECT_EQ(adj.edge_corner[adj.corner_edge[c]], same.front());
    for (uint32_t d : same) EXPECT_EQ(adj.corner_edge[d], adj.corner_edge[c]);
  }
  // Edges are numbered in (lower, upper) order.
  ASSERT_EQ(adj.edge_count(), undirected.size());
  size_t e = 0;
  for (const auto& [a, b] : undirected) {
    uint32_t x, y;
    kiln::edge_vertices(m, adj, uint32_t(e++), x, y);
    EXPECT_EQ(x, a);
    EXPECT_EQ(y, b);
  }
  // vertex_corner: the lowest outgoing half-edge without an opposite, else the lowest.
  for (uint32_t v = 0; v < m.vertex_count(); ++v) {
    uint32_t expected = kInvalid, boundary = kInvalid;
    for (uint32_t c = 0; c < nc; ++c) {
      if (m.corner_vertex[c] != v) continue;
      if (expected == kInvalid) expected = c;
      if (boundary == kInvalid && adj.opposite[c] == kInvalid) boundary = c;
    }
    EXPECT_EQ(adj.vertex_corner[v], boundary != kInvalid ? boundary : expected) << "vertex " << v;
  }
  EXPECT_EQ(adj.vertex_corner.back(), kInvalid);  // the unused vertex
}

TEST(MeshAdjacency, IndependentOfThreadCount) {
  const Mesh m = grid(300, 200);
  const Adjacency many =
      kiln::test::on_threads(kiln::test::kManyThreads, [&] { return kiln::build_adjacency(m); });
  const Adjacency one = kiln::test::on_threads(1, [&] { return kiln::build_adjacency(m); });
  EXPECT_EQ(one.opposite, many.opposite);
  EXPECT_EQ(one.corner_edge, many.corner_edge);
  EXPECT_EQ(one.edge_corner, many.edge_corner);
  EXPECT_EQ(one.vertex_corner, many.vertex_corner);
  // A closed grid of quads: E = 2 nx ny + nx + ny.
  EXPECT_EQ(many.edge_count(), size_t(2 * 300 * 200 + 300 + 200));
}

void expect_same_adjacency(const Adjacency& a, const Adjacency& b) {
  EXPECT_EQ(a.opposite, b.opposite);
  EXPECT_EQ(a.corner_face, b.corner_face);
  EXPECT_EQ(a.vertex_corner, b.vertex_corner);
  EXPECT_EQ(a.corner_edge, b.corner_edge);
  EXPECT_EQ(a.edge_corner, b.edge_corner);
  EXPECT_EQ(a.edge_uses, b.edge_uses);
}

TEST(MeshAdjacency, RebuildingIntoAUsedAdjacencyEqualsAFreshBuild) {
  const Mesh m = messy_mesh();
  Adjacency reused = kiln::build_adjacency(grid(40, 30));  // bigger: capacity left over
  kiln::build_adjacency(m, reused);
  expect_same_adjacency(reused, kiln::build_adjacency(m));
  EXPECT_TRUE(reused.matches(m));
  kiln::build_adjacency(m, reused);  // and again over its own result
  expect_same_adjacency(reused, kiln::build_adjacency(m));
}

// A vertex of valence 100 sorts its bucket on the heap path; the result must
// follow the same rules as small buckets.
TEST(MeshAdjacency, HighValenceVertexFollowsTheSameRules) {
  Mesh m;
  const uint32_t k = 100;
  m.positions.push_back({0, 0, 1});
  for (uint32_t i = 0; i < k; ++i) m.positions.push_back({float(i), 0.0f, 0.0f});
  for (uint32_t i = 0; i < k; ++i) m.add_face({0, 1 + i, 1 + (i + 1) % k}, {}, {});
  const Adjacency adj = kiln::build_adjacency(m);
  ASSERT_EQ(adj.edge_count(), size_t(2 * k));
  for (uint32_t e = 0; e + 1 < adj.edge_count(); ++e) {
    uint32_t a0, b0, a1, b1;
    kiln::edge_vertices(m, adj, e, a0, b0);
    kiln::edge_vertices(m, adj, e + 1, a1, b1);
    EXPECT_TRUE(a0 < a1 || (a0 == a1 && b0 < b1)) << "edge " << e;
  }
  for (uint32_t f = 0; f < k; ++f) {
    const uint32_t c = m.face_begin[f];  // apex -> rim i
    const uint32_t o = adj.opposite[c];  // rim i -> apex, in the previous face
    ASSERT_NE(o, kInvalid);
    EXPECT_EQ(adj.corner_face[o], (f + k - 1) % k);
    EXPECT_EQ(adj.edge_uses[adj.corner_edge[c]], 2u);
    EXPECT_EQ(adj.opposite[c + 1], kInvalid);  // the rim
  }
  EXPECT_EQ(adj.vertex_corner[0], 0u);  // interior apex: its lowest outgoing half-edge
}

TEST(MeshAdjacency, CreaseWeightsFollowEdges) {
  Mesh m = grid(2, 1);                                     // vertices 0 1 2 / 3 4 5
  m.creases = {{1, 4, 2.0f}, {2, 5, 0.5f}, {0, 5, 7.0f}};  // 0-5 is not an edge
  const Adjacency adj = kiln::build_adjacency(m);
  const std::vector<float> w = kiln::edge_crease_weights(m, adj);
  ASSERT_EQ(w.size(), adj.edge_count());
  for (uint32_t e = 0; e < adj.edge_count(); ++e) {
    uint32_t a, b;
    kiln::edge_vertices(m, adj, e, a, b);
    const float expected = (a == 1 && b == 4) ? 2.0f : (a == 2 && b == 5) ? 0.5f : 0.0f;
    EXPECT_EQ(w[e], expected) << a << "-" << b;
  }
}

TEST(MeshAdjacency, MatchesDetectsCountChanges) {
  Mesh m = grid(2, 2);
  const Adjacency adj = kiln::build_adjacency(m);
  EXPECT_TRUE(adj.matches(m));
  m.add_face({0, 1, 4}, {}, {glm::vec2(0), glm::vec2(0), glm::vec2(0)});
  EXPECT_FALSE(adj.matches(m));
}

TEST(MeshWalker, StepsAreConsistent) {
  const Mesh m = messy_mesh();
  const Adjacency adj = kiln::build_adjacency(m);
  for (uint32_t c = 0; c < m.corner_count(); ++c) {
    const Walker w(m, adj, c);
    EXPECT_EQ(w.next().prev(), w);
    EXPECT_EQ(w.prev().next(), w);
    EXPECT_EQ(w.next().vertex(), w.to_vertex());
    EXPECT_EQ(w.next().face(), w.face());
    EXPECT_EQ(w.is_boundary(), !w.opposite().valid());
    if (!w.is_boundary()) {
      EXPECT_EQ(w.opposite().opposite(), w);
      EXPECT_EQ(w.opposite().vertex(), w.to_vertex());
      EXPECT_EQ(w.opposite().to_vertex(), w.vertex());
      EXPECT_NE(w.opposite().face(), w.face());
      EXPECT_EQ(w.opposite().edge(), w.edge());
    }
  }
}

// Angle of the direction from vertex v to the other end of half-edge h.
double direction_angle(const Mesh& m, const Walker& w) {
  const glm::vec3 d = m.positions[w.to_vertex()] - m.positions[w.vertex()];
  return std::atan2(double(d.y), double(d.x));
}

TEST(MeshWalker, CirculatesCounterClockwiseAroundAnInteriorVertex) {
  const Mesh m = grid(3, 3);
  const Adjacency adj = kiln::build_adjacency(m);
  const uint32_t v = 5;  // (1, 1)
  std::vector<uint32_t> corners;
  kiln::for_each_vertex_corner(m, adj, v, [&](uint32_t c) { corners.push_back(c); });
  ASSERT_EQ(corners.size(), 4u);
  std::set<uint32_t> faces;
  for (size_t i = 0; i < corners.size(); ++i) {
    const Walker w(m, adj, corners[i]);
    EXPECT_EQ(w.vertex(), v);
    faces.insert(w.face());
    // Each step turns a quarter counter-clockwise.
    const Walker n(m, adj, corners[(i + 1) % corners.size()]);
    double turn = direction_angle(m, n) - direction_angle(m, w);
    if (turn < 0) turn += 2 * M_PI;
    EXPECT_NEAR(turn, M_PI / 2, 1e-9);
    EXPECT_EQ(w.circulate(), n);
  }
  EXPECT_EQ(faces, (std::set<uint32_t>{0, 1, 3, 4}));
}

TEST(MeshWalker, CirculationCoversABoundaryFanFromItsBoundaryHalfEdge) {
  const Mesh m = grid(3, 3);
  const Adjacency adj = kiln::build_adjacency(m);
  const uint32_t v = 1;  // (1, 0) on the bottom edge, between faces 0 and 1
  std::vector<uint32_t> corners;
  kiln::for_each_vertex_corner(m, adj, v, [&](uint32_t c) { corners.push_back(c); });
  ASSERT_EQ(corners.size(), 2u);
  const Walker first(m, adj, corners[0]);
  EXPECT_TRUE(first.is_boundary());
  EXPECT_EQ(first.face(), 1u);  // the face to the right, then counter-clockwise to face 0
  EXPECT_EQ(Walker(m, adj, corners[1]).face(), 0u);
  EXPECT_FALSE(Walker(m, adj, corners[1]).circulate().valid());
  // A corner vertex has one face.
  std::vector<uint32_t> corner0;
  kiln::for_each_vertex_corner(m, adj, 0, [&](uint32_t c) { corner0.push_back(c); });
  EXPECT_EQ(corner0, std::vector<uint32_t>{0});
}

TEST(MeshCompact, KeepsAttributesInSync) {
  Mesh m = grid(3, 1);                  // vertices 0..3 bottom, 4..7 top; faces 0, 1, 2
  m.positions.push_back({50, 50, 50});  // unused: 8
  m.vertex_selected.resize(m.vertex_count());
  for (size_t v = 0; v < m.vertex_count(); ++v) m.vertex_selected[v] = uint8_t(v % 2);
  m.face_material = {7, 8, 9};
  m.face_selected = {1, 0, 1};
  for (size_t c = 0; c < m.corner_count(); ++c) {
    m.corner_normal.push_back(glm::vec3(0, 0, float(c)));
    m.corner_color.push_back(glm::vec4(float(c)));
  }
  m.creases = {{0, 4, 1.0f}, {2, 6, 2.0f}, {3, 7, 3.0f}};
  const Mesh before = m;
  const uint8_t drop_faces[3] = {1, 0, 0};
  const kiln::IDRemap r = kiln::compact_mesh(m, drop_faces);
  ASSERT_EQ(kiln::mesh_consistency_error(m), "");
  EXPECT_EQ(m.face_count(), 2u);
  EXPECT_EQ(m.vertex_count(), 6u);  // 0, 4 and 8 go
  EXPECT_EQ(r.vertex[0], kInvalid);
  EXPECT_EQ(r.vertex[4], kInvalid);
  EXPECT_EQ(r.vertex[8], kInvalid);
  EXPECT_EQ(r.vertex[1], 0u);
  EXPECT_EQ(r.face, (std::vector<uint32_t>{kInvalid, 0, 1}));
  EXPECT_EQ(m.face_material, (std::vector<uint32_t>{8, 9}));
  EXPECT_EQ(m.face_selected, (std::vector<uint8_t>{0, 1}));
  for (uint32_t c = 0; c < before.corner_count(); ++c) {
    if (r.corner[c] == kInvalid) {
      EXPECT_LT(c, 4u);
      continue;
    }
    const uint32_t n = r.corner[c];
    EXPECT_EQ(m.positions[m.corner_vertex[n]], before.positions[before.corner_vertex[c]]);
    EXPECT_EQ(m.corner_vertex[n], r.vertex[before.corner_vertex[c]]);
    EXPECT_EQ(m.corner_normal[n], before.corner_normal[c]);
    EXPECT_EQ(m.corner_color[n], before.corner_color[c]);
    EXPECT_EQ(m.corner_uv0[n], before.corner_uv0[c]);
  }
  for (uint32_t v = 0; v < before.vertex_count(); ++v)
    if (r.vertex[v] != kInvalid) {
      EXPECT_EQ(m.vertex_selected[r.vertex[v]], before.vertex_selected[v]);
    }
  ASSERT_EQ(m.creases.size(), 2u);
  EXPECT_EQ(m.creases[0].a, r.vertex[2]);
  EXPECT_EQ(m.creases[0].b, r.vertex[6]);
  EXPECT_EQ(m.creases[0].weight, 2.0f);
  EXPECT_EQ(m.creases[1].weight, 3.0f);
}

TEST(MeshCompact, DropsCornersAndTheFacesTheyLeaveDegenerate) {
  Mesh m = grid(2, 1);                                                    // 0 1 2 / 3 4 5
  m.add_face({0, 4, 3}, {}, {glm::vec2(1), glm::vec2(2), glm::vec2(3)});  // face 2
  std::vector<uint8_t> drop_corners(m.corner_count(), 0);
  drop_corners[m.face_begin[0] + 1] = 1;  // face 0 becomes the triangle 0 4 3
  drop_corners[m.face_begin[2] + 2] = 1;  // face 2 keeps only 2 corners: removed
  const kiln::IDRemap r = kiln::compact_mesh(m, {}, drop_corners);
  ASSERT_EQ(kiln::mesh_consistency_error(m), "");
  ASSERT_EQ(m.face_count(), 2u);
  EXPECT_EQ(r.face, (std::vector<uint32_t>{0, 1, kInvalid}));
  EXPECT_EQ(m.face_size(0), 3u);
  EXPECT_EQ(m.corner_uv0[1], glm::vec2(0.5f, 1.0f));  // the corner at vertex 4 kept its UV
  EXPECT_EQ(r.corner[1], kInvalid);
  EXPECT_EQ(r.corner[2], 1u);
}

}  // namespace
