// Welding vertices by position, and the mesh.weld op.
#include <memory>
#include <variant>

#include <gtest/gtest.h>

#include "baker/mesh/mesh.h"
#include "baker/mesh/primitives.h"
#include "baker/mesh/validate.h"
#include "baker/mesh/weld.h"
#include "support/op_harness.h"

namespace {

using kiln::kInvalid;
using kiln::Mesh;

// Gives every corner its own vertex, as glTF exports split meshes at seams.
Mesh split_every_corner(const Mesh& in) {
  Mesh m = in;
  m.positions.clear();
  for (uint32_t& v : m.corner_vertex) {
    m.positions.push_back(in.positions[v]);
    v = uint32_t(m.positions.size() - 1);
  }
  m.vertex_selected.clear();
  m.creases.clear();
  return m;
}

// A unit cube whose six faces each have their own four vertices, flat normals
// and [0, 1] UVs: 24 vertices.
Mesh split_cube() {
  const glm::vec3 p[8] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                          {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  const uint32_t faces[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                {2, 3, 7, 6}, {1, 2, 6, 5}, {0, 4, 7, 3}};
  const glm::vec3 normals[6] = {{0, 0, -1}, {0, 0, 1}, {0, -1, 0},
                                {0, 1, 0},  {1, 0, 0}, {-1, 0, 0}};
  Mesh m;
  for (int f = 0; f < 6; ++f) {
    const uint32_t b = uint32_t(m.positions.size());
    for (int i = 0; i < 4; ++i) m.positions.push_back(p[faces[f][i]]);
    const glm::vec3 n = normals[f];
    m.add_face({b, b + 1, b + 2, b + 3}, {n, n, n, n}, {{0, 0}, {1, 0}, {1, 1}, {0, 1}});
  }
  return m;
}

TEST(MeshWeld, SplitCubeWeldsToEightVerticesClosedWithSeamsKept) {
  Mesh m = split_cube();
  const Mesh before = m;
  ASSERT_EQ(m.vertex_count(), 24u);
  EXPECT_EQ(kiln::validate_mesh(m).boundary_edges, 24u);
  const kiln::IDRemap r = kiln::weld_by_position(m, 0.0f);
  ASSERT_EQ(kiln::mesh_consistency_error(m), "");
  EXPECT_EQ(m.vertex_count(), 8u);
  EXPECT_EQ(m.face_count(), 6u);
  const kiln::MeshValidation v = kiln::validate_mesh(m);
  EXPECT_TRUE(v.closed_manifold()) << v.summary();
  EXPECT_EQ(v.euler_characteristic(), 2);
  EXPECT_EQ(v.edges, 12u);
  // Corner attributes are untouched: the normal and UV seams survive.
  EXPECT_EQ(m.corner_normal, before.corner_normal);
  EXPECT_EQ(m.corner_uv0, before.corner_uv0);
  for (uint32_t c = 0; c < m.corner_count(); ++c) {
    EXPECT_EQ(m.positions[m.corner_vertex[c]], before.positions[before.corner_vertex[c]]);
    EXPECT_EQ(m.corner_vertex[c], r.vertex[before.corner_vertex[c]]);
  }
}

TEST(MeshWeld, SplitSphereWeldsBackToClosed) {
  const Mesh sphere = kiln::make_sphere(1.0f, 24, 12);
  Mesh m = split_every_corner(sphere);
  EXPECT_EQ(m.vertex_count(), m.corner_count());
  kiln::weld_by_position(m, 0.0f);
  const kiln::MeshValidation v = kiln::validate_mesh(m);
  EXPECT_TRUE(v.closed_manifold()) << v.summary();
  EXPECT_EQ(v.euler_characteristic(), 2);
  EXPECT_EQ(m.vertex_count(), sphere.vertex_count());
  EXPECT_EQ(m.corner_uv0, sphere.corner_uv0);
}

TEST(MeshWeld, EpsilonMergesNearbyVerticesOnly) {
  Mesh m = split_cube();
  // Jitter every vertex by less than 1e-4 along a deterministic pattern.
  for (size_t v = 0; v < m.vertex_count(); ++v)
    m.positions[v] += glm::vec3(float(v % 3), float(v % 5), float(v % 7)) * 1.0e-5f;
  Mesh exact = m;
  kiln::weld_by_position(exact, 0.0f);
  EXPECT_GT(exact.vertex_count(), 8u);
  kiln::weld_by_position(m, 1.0e-3f);
  EXPECT_EQ(m.vertex_count(), 8u);
  EXPECT_TRUE(kiln::validate_mesh(m).closed_manifold());
}

TEST(MeshWeld, GreedyRuleJoinsTheLowestRepresentativeWithinReach) {
  Mesh m;
  // 0 and 1 are within epsilon; 2 is within epsilon of 1 but not of 0, and 1
  // is no representative, so 2 stays. 3 is within reach of 0 and 2: 0 wins.
  m.positions = {{0, 0, 0}, {0.6f, 0, 0}, {1.2f, 0, 0}, {0.5f, 0.5f, 0}};
  const std::vector<uint32_t> rep = kiln::weld_representatives(m, 1.0f);
  EXPECT_EQ(rep, (std::vector<uint32_t>{0, 0, 2, 0}));
  // Across cell borders too (cells are epsilon wide).
  m.positions = {{0.99f, 0.99f, 0.99f}, {1.01f, 1.01f, 1.01f}, {3, 3, 3}};
  EXPECT_EQ(kiln::weld_representatives(m, 0.1f), (std::vector<uint32_t>{0, 0, 2}));
  // Exactly equal, also -0 and 0.
  m.positions = {{1, 2, 3}, {0.0f, 0, 0}, {1, 2, 3}, {-0.0f, 0, 0}};
  EXPECT_EQ(kiln::weld_representatives(m, 0.0f), (std::vector<uint32_t>{0, 1, 0, 1}));
}

TEST(MeshWeld, CollapsedCornersAndFacesGo) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {1, 1.001f, 0}, {0, 1, 0}, {2, 1, 0}};
  m.add_face({0, 1, 2, 3, 4}, {}, {});  // 2 and 3 merge: a quad remains
  m.add_face({1, 5, 3, 2}, {}, {});     // 2 and 3 merge (last into first): a triangle remains
  m.add_face({2, 5, 3}, {}, {});        // collapses to a line: removed
  m.creases = {{1, 3, 2.0f}, {1, 2, 1.0f}, {2, 3, 4.0f}};
  m.face_material = {0, 1, 2};
  kiln::weld_by_position(m, 0.01f);
  ASSERT_EQ(kiln::mesh_consistency_error(m), "");
  ASSERT_EQ(m.face_count(), 2u);
  EXPECT_EQ(m.face_size(0), 4u);
  EXPECT_EQ(m.face_size(1), 3u);
  EXPECT_EQ(m.face_material, (std::vector<uint32_t>{0, 1}));
  EXPECT_EQ(m.vertex_count(), 5u);
  // 1-3 and 1-2 land on one edge: the higher weight stays; 2-3 vanished.
  ASSERT_EQ(m.creases.size(), 1u);
  EXPECT_EQ(m.creases[0].a, 1u);
  EXPECT_EQ(m.creases[0].b, 2u);
  EXPECT_EQ(m.creases[0].weight, 2.0f);
}

TEST(MeshWeld, OpWeldsTheSplitCube) {
  kiln::test::TestInputs in;
  in.add("in", std::make_shared<Mesh>(split_cube()));
  const auto out = std::get<std::shared_ptr<Mesh>>(
      kiln::test::run_op("mesh.weld", nlohmann::json::object(), in));
  EXPECT_EQ(out->vertex_count(), 8u);
  EXPECT_TRUE(kiln::validate_mesh(*out).closed_manifold());
  EXPECT_THROW(kiln::test::run_op("mesh.weld", {{"epsilon", -1.0}}, in), std::invalid_argument);
}

}  // namespace
