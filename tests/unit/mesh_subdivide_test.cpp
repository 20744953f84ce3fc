#include "baker/mesh/subdivide.h"
#include "baker/mesh/validate.h"

#include <cmath>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <utility>
#include <variant>

#include <gtest/gtest.h>

#include "baker/mesh/face_geometry.h"
#include "baker/mesh/primitives.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "support/mesh_fixtures.h"
#include "support/op_harness.h"
#include "support/threads.h"

namespace {

using kiln::test::is_closed_manifold;
using kiln::test::tetrahedron;

using kiln::Mesh;

std::shared_ptr<Mesh> run_subdivide(const Mesh& in, const nlohmann::json& overrides) {
  kiln::test::TestInputs inputs;
  inputs.add("in", std::make_shared<Mesh>(in));
  return std::get<std::shared_ptr<Mesh>>(kiln::test::run_op("mesh.subdivide", overrides, inputs));
}

void expect_all_quads(const Mesh& m) {
  for (size_t f = 0; f < m.face_count(); ++f) ASSERT_EQ(m.face_size(f), 4u) << "face " << f;
}

// Every edge of a mesh, a < b.
std::set<std::pair<uint32_t, uint32_t>> undirected_edges(const Mesh& m) {
  std::set<std::pair<uint32_t, uint32_t>> edges;
  for (size_t f = 0; f < m.face_count(); ++f) {
    const uint32_t b = m.face_begin[f], n = m.face_size(f);
    for (uint32_t i = 0; i < n; ++i) {
      const uint32_t u = m.corner_vertex[b + i], v = m.corner_vertex[b + (i + 1) % n];
      edges.insert({std::min(u, v), std::max(u, v)});
    }
  }
  return edges;
}

void crease_all_edges(Mesh& m, float weight) {
  m.creases.clear();
  for (const auto& [a, b] : undirected_edges(m)) m.creases.push_back({a, b, weight});
}

// A prism over a regular pentagon: two pentagons and five quads, outward.
Mesh pentagon_prism() {
  Mesh m;
  for (int k = 0; k < 2; ++k)
    for (int i = 0; i < 5; ++i) {
      const float a = float(i) * 2.0f * 3.14159265f / 5.0f;
      m.positions.push_back({std::cos(a), k == 0 ? -0.5f : 0.5f, -std::sin(a)});
    }
  m.add_face({4, 3, 2, 1, 0}, {}, {});  // bottom, seen from below
  m.add_face({5, 6, 7, 8, 9}, {}, {});  // top
  for (uint32_t i = 0; i < 5; ++i) {
    const uint32_t j = (i + 1) % 5;
    m.add_face({i, j, j + 5, i + 5}, {}, {});
  }
  return m;
}

void expect_outward_unit_normals(const Mesh& m) {
  ASSERT_EQ(m.corner_normal.size(), m.corner_count());
  for (size_t f = 0; f < m.face_count(); ++f) {
    const glm::dvec3 c = kiln::face_centroid(m, f);
    EXPECT_GT(glm::dot(kiln::face_area_vector(m, f), c), 0.0) << "face " << f << " turned inward";
    for (uint32_t i = m.face_begin[f]; i < m.face_begin[f + 1]; ++i) {
      EXPECT_NEAR(glm::length(m.corner_normal[i]), 1.0f, 1e-5f);
      EXPECT_GT(glm::dot(glm::dvec3(m.corner_normal[i]), c), 0.0);
    }
  }
}

TEST(MeshSubdivide, CubeTwiceIsClosedWith96QuadsShrunkInward) {
  const Mesh cube = kiln::make_cube(glm::vec3(1.0f), glm::ivec3(1));
  const auto out = run_subdivide(cube, {{"levels", 2}});
  ASSERT_EQ(kiln::mesh_consistency_error(*out), "");
  EXPECT_EQ(out->face_count(), 96u);
  expect_all_quads(*out);
  EXPECT_TRUE(is_closed_manifold(*out));
  const size_t edges = kiln::validate_mesh(*out).edges;
  EXPECT_EQ(int(out->vertex_count()) - int(edges) + int(out->face_count()), 2);  // sphere
  const float corner = glm::length(glm::vec3(0.5f));
  for (const glm::vec3& p : out->positions) EXPECT_LT(glm::length(p), corner - 0.05f);
  // The cube's corners are vertices 0..7 still (vertex children come first)
  // and lie strictly inside the cube now.
  for (uint32_t v = 0; v < 8; ++v) {
    const glm::vec3 p = out->positions[v];
    EXPECT_LT(std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}), 0.45f) << v;
  }
  expect_outward_unit_normals(*out);
  EXPECT_TRUE(out->corner_tangent.empty());
}

TEST(MeshSubdivide, FullyCreasedCubeStaysOnTheCubeSurface) {
  Mesh cube = kiln::make_cube(glm::vec3(1.0f), glm::ivec3(1));
  crease_all_edges(cube, 10.0f);
  ASSERT_EQ(cube.creases.size(), 12u);
  const auto out = run_subdivide(cube, {{"levels", 2}});
  EXPECT_EQ(out->face_count(), 96u);
  for (const glm::vec3& p : out->positions)
    EXPECT_NEAR(std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}), 0.5f, 1e-5f);
  for (uint32_t v = 0; v < 8; ++v)
    EXPECT_NEAR(glm::length(out->positions[v]), glm::length(glm::vec3(0.5f)), 1e-5f);
  // The 12 edges are now 48 child edges, still infinitely sharp, and every
  // crease is an edge of the output.
  ASSERT_EQ(out->creases.size(), 48u);
  const auto edges = undirected_edges(*out);
  for (const kiln::EdgeCrease& c : out->creases) {
    EXPECT_FLOAT_EQ(c.weight, 10.0f);
    EXPECT_TRUE(edges.count({c.a, c.b}));
    const glm::vec3 pa = out->positions[c.a], pb = out->positions[c.b];
    // Both ends on one cube edge: two coordinates at +-0.5.
    int on_edge = 0;
    for (int k = 0; k < 3; ++k)
      on_edge += std::abs(std::abs(pa[k]) - 0.5f) < 1e-5f && std::abs(pa[k] - pb[k]) < 1e-5f;
    EXPECT_EQ(on_edge, 2);
  }
  EXPECT_EQ(kiln::mesh_consistency_error(*out), "");
}

TEST(MeshSubdivide, SemiSharpCreaseLosesOneUnitPerLevel) {
  Mesh cube = kiln::make_cube(glm::vec3(1.0f), glm::ivec3(1));
  crease_all_edges(cube, 2.0f);
  const auto one = run_subdivide(cube, {{"levels", 1}});
  ASSERT_EQ(one->creases.size(), 24u);
  for (const kiln::EdgeCrease& c : one->creases) EXPECT_FLOAT_EQ(c.weight, 1.0f);
  EXPECT_TRUE(run_subdivide(cube, {{"levels", 2}})->creases.empty());
  // Semi-sharp sits between smooth and sharp: compare the mean distance from
  // the centre after 3 levels.
  auto mean_radius = [](const Mesh& m) {
    double sum = 0.0;
    for (const glm::vec3& p : m.positions) sum += glm::length(p);
    return sum / double(m.positions.size());
  };
  Mesh sharp_cube = cube;
  crease_all_edges(sharp_cube, 10.0f);
  const double smooth =
      mean_radius(*run_subdivide(kiln::make_cube(glm::vec3(1.0f), glm::ivec3(1)), {{"levels", 3}}));
  const double semi = mean_radius(*run_subdivide(cube, {{"levels", 3}}));
  const double sharp = mean_radius(*run_subdivide(sharp_cube, {{"levels", 3}}));
  EXPECT_LT(smooth + 0.01, semi);
  EXPECT_LT(semi + 0.01, sharp);
}

TEST(MeshSubdivide, LevelsZeroIsIdentity) {
  Mesh cube = kiln::make_cube(glm::vec3(1.0f, 2.0f, 3.0f), glm::ivec3(2));
  crease_all_edges(cube, 3.0f);
  const auto out = run_subdivide(cube, {{"levels", 0}});
  EXPECT_EQ(out->positions, cube.positions);
  EXPECT_EQ(out->face_begin, cube.face_begin);
  EXPECT_EQ(out->corner_vertex, cube.corner_vertex);
  EXPECT_EQ(out->corner_normal, cube.corner_normal);
  EXPECT_EQ(out->corner_uv0, cube.corner_uv0);
  EXPECT_EQ(out->creases.size(), cube.creases.size());
}

TEST(MeshSubdivide, TrianglesAndPentagonsBecomeClosedQuadMeshes) {
  for (const Mesh& in : {tetrahedron(), pentagon_prism()}) {
    const auto out = run_subdivide(in, {{"levels", 2}});
    ASSERT_EQ(kiln::mesh_consistency_error(*out), "");
    EXPECT_EQ(out->face_count(), in.corner_count() * 4);
    expect_all_quads(*out);
    EXPECT_TRUE(is_closed_manifold(*out));
    const size_t edges = kiln::validate_mesh(*out).edges;
    EXPECT_EQ(int(out->vertex_count()) - int(edges) + int(out->face_count()), 2);
    expect_outward_unit_normals(*out);
  }
}

TEST(MeshSubdivide, UvSeamsSurviveAndStayOnTheirSide) {
  Mesh cube = kiln::make_cube(glm::vec3(1.0f), glm::ivec3(1));
  crease_all_edges(cube, 10.0f);
  const auto out = run_subdivide(cube, {{"levels", 2}, {"uv_linear", "all"}});
  ASSERT_EQ(out->corner_uv0.size(), out->corner_count());
  // On the +Z side right is +X and up is +Y, v running down: u = x + 0.5,
  // v = 0.5 - y. Sharp edges keep a regular grid, linear UVs follow it.
  int on_front = 0;
  for (size_t f = 0; f < out->face_count(); ++f) {
    if (kiln::face_normal(*out, f).z < 0.99f) continue;
    for (uint32_t c = out->face_begin[f]; c < out->face_begin[f + 1]; ++c) {
      const glm::vec3 p = out->positions[out->corner_vertex[c]];
      EXPECT_NEAR(out->corner_uv0[c].x, p.x + 0.5f, 1e-5f);
      EXPECT_NEAR(out->corner_uv0[c].y, 0.5f - p.y, 1e-5f);
      ++on_front;
    }
  }
  EXPECT_EQ(on_front, 16 * 4);
}

TEST(MeshSubdivide, UvsAreSplitExactlyOnTheOriginalSeams) {
  Mesh cube = kiln::make_cube(glm::vec3(1.0f), glm::ivec3(1));
  crease_all_edges(cube, 10.0f);  // keeps points on the cube to classify them
  const auto out = run_subdivide(cube, {{"levels", 2}});
  auto distinct_uvs = [](const Mesh& m) {
    std::map<uint32_t, std::set<std::pair<float, float>>> uvs;
    for (size_t c = 0; c < m.corner_count(); ++c)
      uvs[m.corner_vertex[c]].insert({m.corner_uv0[c].x, m.corner_uv0[c].y});
    return uvs;
  };
  const auto before = distinct_uvs(cube);
  const auto uvs = distinct_uvs(*out);
  int split_edge_points = 0;
  for (const auto& [v, set] : uvs) {
    const glm::vec3 p = out->positions[v];
    int on_faces = 0;
    for (int k = 0; k < 3; ++k) on_faces += std::abs(std::abs(p[k]) - 0.5f) < 1e-5f;
    if (on_faces == 3) {
      // Vertex children keep their parent's index.
      EXPECT_EQ(set.size(), before.at(v).size()) << "cube corner " << v;
    } else if (on_faces == 1) {
      EXPECT_EQ(set.size(), 1u) << "inside a side " << v;
    } else {
      EXPECT_LE(set.size(), 2u) << v;
      split_edge_points += set.size() == 2;
    }
  }
  // 3 new points on each of the 12 edges; the two sides' UVs only meet at the
  // midpoints of the two edges where both sides run u the opposite way.
  EXPECT_GE(split_edge_points, 12 * 3 - 2);
  for (const glm::vec2& t : out->corner_uv0) {
    EXPECT_GE(t.x, -1e-6f);
    EXPECT_LE(t.x, 1.0f + 1e-6f);
    EXPECT_GE(t.y, -1e-6f);
    EXPECT_LE(t.y, 1.0f + 1e-6f);
  }
}

TEST(MeshSubdivide, ChildFacesInheritMaterialAndSelection) {
  Mesh cube = kiln::make_cube(glm::vec3(1.0f), glm::ivec3(1));
  cube.face_selected.assign(6, 0);
  cube.vertex_selected.assign(8, 1);
  for (uint32_t f = 0; f < 6; ++f) cube.face_material[f] = f;
  cube.face_selected[2] = 1;
  const auto out = run_subdivide(cube, {{"levels", 2}});
  ASSERT_EQ(out->face_material.size(), 96u);
  std::map<uint32_t, int> per_material;
  for (uint32_t m : out->face_material) ++per_material[m];
  for (uint32_t f = 0; f < 6; ++f) EXPECT_EQ(per_material[f], 16);
  ASSERT_EQ(out->face_selected.size(), 96u);
  for (size_t f = 0; f < 96; ++f) EXPECT_EQ(out->face_selected[f], out->face_material[f] == 2);
  ASSERT_EQ(out->vertex_selected.size(), out->vertex_count());
  for (uint8_t s : out->vertex_selected) EXPECT_EQ(s, 1);
}

TEST(MeshSubdivide, OpenGridBoundaryRuleChoosesWhetherCornersStay) {
  Mesh quad;
  quad.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  quad.add_face({0, 1, 2, 3}, {}, {});
  const auto pinned = run_subdivide(quad, {{"levels", 2}, {"boundary", "edges_and_corners"}});
  const auto free = run_subdivide(quad, {{"levels", 2}, {"boundary", "edges"}});
  EXPECT_EQ(pinned->positions[0], glm::vec3(0.0f));
  EXPECT_GT(glm::length(free->positions[0]), 0.1f);
  EXPECT_EQ(pinned->face_count(), 16u);
}

TEST(MeshSubdivide, NormalsOffLeavesNoneAndTheSameSurface) {
  const Mesh cube = kiln::make_cube(glm::vec3(1.0f), glm::ivec3(2));
  const auto with = run_subdivide(cube, {{"levels", 2}});
  const auto without = run_subdivide(cube, {{"levels", 2}, {"normals", false}});
  ASSERT_FALSE(with->corner_normal.empty());
  EXPECT_TRUE(without->corner_normal.empty());
  EXPECT_EQ(kiln::mesh_consistency_error(*without), "");
  EXPECT_EQ(with->positions, without->positions);
  EXPECT_EQ(with->corner_vertex, without->corner_vertex);
  EXPECT_EQ(with->corner_uv0, without->corner_uv0);
}

TEST(MeshSubdivide, FaceCapNamesLevelsAndTheFlag) {
  const Mesh big = kiln::make_cube(glm::vec3(1.0f), glm::ivec3(256));  // 393216 quads
  // 4 levels would make 100663296 faces, over the default --max-faces (16 Mi).
  try {
    run_subdivide(big, {{"levels", 4}});
    FAIL() << "expected an OpError";
  } catch (const kiln::OpError& e) {
    EXPECT_EQ(e.param(), "levels");
    const std::string msg = e.what();
    EXPECT_NE(msg.find("100663296"), std::string::npos) << msg;
    EXPECT_NE(msg.find("--max-faces"), std::string::npos) << msg;
  }
  EXPECT_EQ(kiln::subdivided_face_count(big, 3), 393216u * 4 * 4 * 4);
}

TEST(MeshSubdivide, RefusesMoreFacesThan32BitIndicesAllowWhateverTheLimit) {
  // One polygon of 2^22 + 1 corners: 4 levels would make 2^28 + 64 quads.
  const size_t n = (size_t(1) << 22) + 1;
  Mesh poly;
  poly.positions.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const float a = float(i) * (6.2831853f / float(n));
    poly.positions[i] = glm::vec3(std::cos(a), 0.0f, std::sin(a));
  }
  poly.vertex_selected.assign(n, 0);
  poly.face_begin = {0, uint32_t(n)};
  poly.corner_vertex.resize(n);
  for (size_t i = 0; i < n; ++i) poly.corner_vertex[i] = uint32_t(n - 1 - i);
  poly.face_material = {0};
  poly.face_selected = {0};
  ASSERT_EQ(kiln::mesh_consistency_error(poly), "");
  EXPECT_EQ(kiln::subdivided_face_count(poly, 4), kiln::kMaxSubdivideFaces + 64);
  EXPECT_THROW(kiln::subdivide_catmull_clark(poly, {4}), std::invalid_argument);
}

TEST(MeshSubdivide, SameOutputOnOneThreadAsOnMany) {
  Mesh cube = kiln::make_cube(glm::vec3(1.0f), glm::ivec3(40));
  const auto a = kiln::test::on_threads(kiln::test::kManyThreads, [&] {
    return run_subdivide(cube, {{"levels", 2}});
  });
  const auto b = kiln::test::on_threads(1, [&] { return run_subdivide(cube, {{"levels", 2}}); });
  EXPECT_EQ(a->positions, b->positions);
  EXPECT_EQ(a->corner_normal, b->corner_normal);
  EXPECT_EQ(a->corner_uv0, b->corner_uv0);
}

}  // namespace
