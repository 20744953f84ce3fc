#include "baker/mesh/crease.h"

#include <cmath>
#include <memory>
#include <variant>

#include <gtest/gtest.h>

#include "baker/mesh/adjacency.h"
#include "baker/mesh/primitives.h"
#include "baker/mesh/select.h"
#include "baker/mesh/subdivide.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "support/op_harness.h"

namespace {

using kiln::Mesh;

std::shared_ptr<Mesh> run_crease(const Mesh& in, const nlohmann::json& overrides) {
  kiln::test::TestInputs inputs;
  inputs.add("in", std::make_shared<Mesh>(in));
  return std::get<std::shared_ptr<Mesh>>(kiln::test::run_op("mesh.crease", overrides, inputs));
}

// Creases listed once per edge, a < b, in (a, b) order (the consistency check
// covers that), and only on edges the mesh has.
void expect_sorted_unique_edges(const Mesh& m) {
  EXPECT_EQ(kiln::mesh_consistency_error(m), "");
  const kiln::Adjacency adj = kiln::build_adjacency(m);
  const std::vector<float> w = kiln::edge_crease_weights(m, adj);
  size_t listed = 0;
  for (float x : w) listed += x > 0.0f;
  EXPECT_EQ(listed, m.creases.size());
}

TEST(MeshCrease, Angle30CreasesAllTwelveCubeEdges) {
  const auto out = run_crease(kiln::make_cube(glm::vec3(1.0f), glm::ivec3(1)), {{"angle", 30}});
  ASSERT_EQ(out->creases.size(), 12u);
  expect_sorted_unique_edges(*out);
  for (const kiln::EdgeCrease& c : out->creases) {
    EXPECT_FLOAT_EQ(c.weight, 10.0f);
    // Cube edges join vertices that differ in exactly one coordinate.
    const glm::vec3 d = out->positions[c.b] - out->positions[c.a];
    EXPECT_EQ((d.x != 0) + (d.y != 0) + (d.z != 0), 1);
  }
}

TEST(MeshCrease, FlatInteriorEdgesOfASegmentedCubeStaySmooth) {
  // 2 segments: 48 edges, of which the 12 cube edges (24 halves) are sharp.
  const auto out = run_crease(kiln::make_cube(glm::vec3(1.0f), glm::ivec3(2)), {{"angle", 30}});
  EXPECT_EQ(out->creases.size(), 24u);
  const auto sphere = run_crease(kiln::make_sphere(1.0f, 32, 16), {{"angle", 30}});
  EXPECT_TRUE(sphere->creases.empty());
  const auto all = run_crease(kiln::make_sphere(1.0f, 32, 16), {{"angle", 1}});
  EXPECT_FALSE(all->creases.empty());
}

TEST(MeshCrease, SubdividingTheCreasedCubeKeepsItSharp) {
  const auto creased = run_crease(kiln::make_cube(glm::vec3(1.0f), glm::ivec3(1)), {{"angle", 30}});
  const Mesh out = kiln::subdivide_catmull_clark(*creased, {3});
  for (const glm::vec3& p : out.positions)
    EXPECT_NEAR(std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}), 0.5f, 1e-5f);
}

TEST(MeshCrease, SelectedEdgesAreThoseWithBothVerticesSelected) {
  Mesh cube = kiln::make_cube(glm::vec3(1.0f), glm::ivec3(1));
  std::vector<uint8_t> faces(6, 0);
  faces[0] = 1;
  kiln::apply_selection(cube, kiln::SelectTarget::faces, faces, kiln::SelectCombine::replace);
  const auto out = run_crease(cube, {{"edges", "selected"}, {"weight", 3}});
  ASSERT_EQ(out->creases.size(), 4u);
  const std::vector<uint8_t> sel = kiln::selected_vertex_mask(*out);
  for (const kiln::EdgeCrease& c : out->creases) {
    EXPECT_TRUE(sel[c.a] && sel[c.b]);
    EXPECT_FLOAT_EQ(c.weight, 3.0f);
  }
  expect_sorted_unique_edges(*out);
}

TEST(MeshCrease, WeightZeroRemovesAndOthersStay) {
  Mesh cube = *run_crease(kiln::make_cube(glm::vec3(1.0f), glm::ivec3(1)), {{"angle", 30}});
  std::vector<uint8_t> faces(6, 0);
  faces[4] = 1;
  kiln::apply_selection(cube, kiln::SelectTarget::faces, faces, kiln::SelectCombine::replace);
  const auto out = run_crease(cube, {{"edges", "selected"}, {"weight", 0}});
  EXPECT_EQ(out->creases.size(), 8u);
  const std::vector<uint8_t> sel = kiln::selected_vertex_mask(*out);
  for (const kiln::EdgeCrease& c : out->creases) EXPECT_FALSE(sel[c.a] && sel[c.b]);
  expect_sorted_unique_edges(*out);
}

}  // namespace
