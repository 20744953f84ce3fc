#include <cmath>
#include <memory>
#include <variant>

#include <gtest/gtest.h>

#include "baker/mesh/face_geometry.h"
#include "baker/mesh/primitives.h"
#include "baker/mesh/select.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "support/mesh_fixtures.h"
#include "support/op_harness.h"

namespace {

using kiln::Mesh;

// Runs `op` on a copy of `in` with its defaults updated by `overrides`.
Mesh run(const char* op, const Mesh& in, const nlohmann::json& overrides) {
  return kiln::test::run_mesh_op(op, in, overrides);
}

size_t count(const std::vector<uint8_t>& m) {
  return kiln::test::count_set(m);
}

// Both rules of the selection model hold for a face selection.
void expect_vertices_follow_faces(const Mesh& m) {
  ASSERT_EQ(m.face_selected.size(), m.face_count());
  ASSERT_EQ(m.vertex_selected.size(), m.vertex_count());
  std::vector<uint8_t> expected(m.vertex_count(), 0);
  for (size_t f = 0; f < m.face_count(); ++f)
    if (m.face_selected[f])
      for (uint32_t c = m.face_begin[f]; c < m.face_begin[f + 1]; ++c)
        expected[m.corner_vertex[c]] = 1;
  EXPECT_EQ(m.vertex_selected, expected);
}

TEST(SelectOp, BoxPicksExactlyTheFacesWhoseCentroidIsInside) {
  // Cube of side 2, 4 segments: the top side's 16 centroids sit at y = 1,
  // every other centroid at y <= 0.75.
  const Mesh cube = kiln::make_cube({2, 2, 2}, glm::ivec3(4));
  const Mesh m = run("mesh.select", cube,
                     {{"mode", "box"}, {"min", {-1.01, 0.9, -1.01}}, {"max", {1.01, 1.01, 1.01}}});
  for (size_t f = 0; f < m.face_count(); ++f)
    EXPECT_EQ(m.face_selected[f] != 0, kiln::face_centroid(m, f).y > 0.99) << f;
  EXPECT_EQ(count(m.face_selected), 16u);
  EXPECT_EQ(count(m.vertex_selected), 25u);
  expect_vertices_follow_faces(m);
}

TEST(SelectOp, VertexSelectionSelectsTheFacesItCovers) {
  const Mesh cube = kiln::make_cube({2, 2, 2}, glm::ivec3(2));
  // The 9 top vertices and nothing else: only the 4 top faces are covered;
  // the side faces touching the top edge have two unselected corners.
  const Mesh m =
      run("mesh.select", cube,
          {{"mode", "box"}, {"target", "vertices"}, {"min", {-2, 0.99, -2}}, {"max", {2, 2, 2}}});
  EXPECT_EQ(count(m.vertex_selected), 9u);
  EXPECT_EQ(count(m.face_selected), 4u);
  for (size_t f = 0; f < m.face_count(); ++f)
    if (m.face_selected[f]) {
      EXPECT_NEAR(kiln::face_centroid(m, f).y, 1.0, 1e-6);
    }
}

TEST(SelectOp, InvertOfInvertIsIdentity) {
  const Mesh sphere = kiln::make_sphere(1.0f, 16, 8);
  const Mesh some =
      run("mesh.select", sphere, {{"mode", "sphere"}, {"center", {1, 0, 0}}, {"radius", 0.8}});
  ASSERT_GT(count(some.face_selected), 0u);
  ASSERT_LT(count(some.face_selected), some.face_count());
  const Mesh once = run("mesh.select", some, {{"mode", "invert"}});
  EXPECT_EQ(count(once.face_selected), some.face_count() - count(some.face_selected));
  for (size_t f = 0; f < some.face_count(); ++f)
    EXPECT_NE(once.face_selected[f], some.face_selected[f]);
  expect_vertices_follow_faces(once);
  const Mesh twice = run("mesh.select", once, {{"mode", "invert"}});
  EXPECT_EQ(twice.face_selected, some.face_selected);
  EXPECT_EQ(twice.vertex_selected, some.vertex_selected);
}

TEST(SelectOp, GrowThenShrinkOnAClosedMeshReturnsTheSelection) {
  const Mesh sphere = kiln::make_sphere(1.0f, 32, 16);
  for (const char* target : {"faces", "vertices"}) {
    const Mesh cap =
        run("mesh.select", sphere,
            {{"mode", "box"}, {"target", target}, {"min", {-2, 0.3, -2}}, {"max", {2, 2, 2}}});
    const Mesh grown = run("mesh.select", cap, {{"mode", "grow"}, {"target", target}});
    EXPECT_GT(count(grown.face_selected), count(cap.face_selected)) << target;
    EXPECT_GT(count(grown.vertex_selected), count(cap.vertex_selected)) << target;
    const Mesh back = run("mesh.select", grown, {{"mode", "shrink"}, {"target", target}});
    EXPECT_EQ(back.face_selected, cap.face_selected) << target;
    EXPECT_EQ(back.vertex_selected, cap.vertex_selected) << target;
  }
}

TEST(SelectOp, GrowAddsExactlyTheFacesSharingAVertex) {
  // One quad in the middle of a cube side of 3 x 3 grows to the whole side.
  const Mesh cube = kiln::make_cube({3, 3, 3}, glm::ivec3(3));
  const Mesh one = run("mesh.select", cube,
                       {{"mode", "box"}, {"min", {-0.1, 1.4, -0.1}}, {"max", {0.1, 1.6, 0.1}}});
  ASSERT_EQ(count(one.face_selected), 1u);
  const Mesh grown = run("mesh.select", one, {{"mode", "grow"}});
  EXPECT_EQ(count(grown.face_selected), 9u);
  const Mesh twice = run("mesh.select", one, {{"mode", "grow"}, {"rings", 2}});
  // The side, plus the 4 x 3 adjoining rows of the neighbouring sides.
  EXPECT_EQ(count(twice.face_selected), 9u + 12u);
}

TEST(SelectOp, RandomIsReproducibleAndNearThePercentage) {
  const Mesh cube = kiln::make_cube({1, 1, 1}, glm::ivec3(41));  // 10086 faces
  ASSERT_GT(cube.face_count(), 10000u);
  for (double p : {10.0, 30.0, 75.0}) {
    const Mesh a = run("mesh.select", cube, {{"mode", "random"}, {"seed", 7}, {"percentage", p}});
    const Mesh b = run("mesh.select", cube, {{"mode", "random"}, {"seed", 7}, {"percentage", p}});
    EXPECT_EQ(a.face_selected, b.face_selected);
    const double got = 100.0 * double(count(a.face_selected)) / double(cube.face_count());
    // The binomial standard deviation is under 0.5 percentage points here.
    EXPECT_NEAR(got, p, 2.0);
    const Mesh c = run("mesh.select", cube, {{"mode", "random"}, {"seed", 8}, {"percentage", p}});
    EXPECT_NE(a.face_selected, c.face_selected);
  }
  EXPECT_EQ(count(kiln::random_mask(1000, 3, 0.0)), 0u);
  EXPECT_EQ(count(kiln::random_mask(1000, 3, 100.0)), 1000u);
}

TEST(SelectOp, NormalPicksFacesWithinTheAngle) {
  const Mesh cube = kiln::make_cube({1, 1, 1}, glm::ivec3(2));
  const Mesh top =
      run("mesh.select", cube, {{"mode", "normal"}, {"direction", {0, 1, 0}}, {"angle", 10}});
  EXPECT_EQ(count(top.face_selected), 4u);
  // The sides are exactly at 90 degrees and count as within.
  const Mesh half =
      run("mesh.select", cube, {{"mode", "normal"}, {"direction", {0, 1, 0}}, {"angle", 90}});
  EXPECT_EQ(count(half.face_selected), 20u);
  // For vertices: any adjacent face within the angle.
  const Mesh verts =
      run("mesh.select", cube,
          {{"mode", "normal"}, {"target", "vertices"}, {"direction", {0, 1, 0}}, {"angle", 10}});
  EXPECT_EQ(count(verts.vertex_selected), 9u);
  EXPECT_THROW(run("mesh.select", cube, {{"mode", "normal"}, {"direction", {0, 0, 0}}}),
               kiln::OpError);
}

TEST(SelectOp, MaterialAndCombineModes) {
  Mesh cube = kiln::make_cube({1, 1, 1}, glm::ivec3(1));
  cube.face_material = {0, 1, 1, 2, 1, 0};
  const Mesh ones = run("mesh.select", cube, {{"mode", "material"}, {"slot", 1}});
  EXPECT_EQ(ones.face_selected, (std::vector<uint8_t>{0, 1, 1, 0, 1, 0}));
  const Mesh added =
      run("mesh.select", ones, {{"mode", "material"}, {"slot", 2}, {"combine", "add"}});
  EXPECT_EQ(added.face_selected, (std::vector<uint8_t>{0, 1, 1, 1, 1, 0}));
  const Mesh sub =
      run("mesh.select", added, {{"mode", "material"}, {"slot", 1}, {"combine", "subtract"}});
  EXPECT_EQ(sub.face_selected, (std::vector<uint8_t>{0, 0, 0, 1, 0, 0}));
  const Mesh inter =
      run("mesh.select", added, {{"mode", "material"}, {"slot", 2}, {"combine", "intersect"}});
  EXPECT_EQ(inter.face_selected, (std::vector<uint8_t>{0, 0, 0, 1, 0, 0}));
  expect_vertices_follow_faces(inter);
  const Mesh none = run("mesh.select", added, {{"mode", "none"}});
  EXPECT_EQ(count(none.face_selected), 0u);
  EXPECT_EQ(count(none.vertex_selected), 0u);
  EXPECT_FALSE(kiln::has_selection(none));
}

TEST(DeleteOp, RemovesSelectedFacesAndUnusedVerticesInSync) {
  Mesh cube = kiln::make_cube({2, 2, 2}, glm::ivec3(2));
  cube.corner_color.assign(cube.corner_count(), glm::vec4(1));
  for (size_t c = 0; c < cube.corner_count(); ++c)
    cube.corner_color[c] = glm::vec4(cube.positions[cube.corner_vertex[c]], 1);
  // Crease every unit-length edge with a weight made of its endpoints' heights.
  uint32_t top_center = ~0u;
  for (uint32_t v = 0; v < cube.vertex_count(); ++v)
    if (cube.positions[v] == glm::vec3(0, 1, 0)) top_center = v;
  ASSERT_NE(top_center, ~0u);
  for (uint32_t v = 0; v < cube.vertex_count(); ++v)
    for (uint32_t w = v + 1; w < cube.vertex_count(); ++w)
      if (glm::length(cube.positions[v] - cube.positions[w]) == 1.0f)
        cube.creases.push_back({v, w, 3 + cube.positions[v].y + cube.positions[w].y});
  const size_t creases_at_center = 4;
  const Mesh top =
      run("mesh.select", cube, {{"mode", "normal"}, {"direction", {0, 1, 0}}, {"angle", 1}});
  ASSERT_EQ(count(top.face_selected), 4u);
  const Mesh m = run("mesh.delete", top, nlohmann::json::object());
  EXPECT_EQ(kiln::mesh_consistency_error(m), "");
  EXPECT_EQ(m.face_count(), 20u);
  EXPECT_EQ(m.vertex_count(), 25u);  // only the top centre was used by top faces alone
  EXPECT_EQ(m.creases.size(), cube.creases.size() - creases_at_center);
  EXPECT_FALSE(kiln::has_selection(m));
  for (const glm::vec3& p : m.positions) EXPECT_NE(p, glm::vec3(0, 1, 0));
  for (size_t c = 0; c < m.corner_count(); ++c)
    EXPECT_EQ(m.corner_color[c], glm::vec4(m.positions[m.corner_vertex[c]], 1));
  for (const kiln::EdgeCrease& e : m.creases) {
    EXPECT_EQ(glm::length(m.positions[e.a] - m.positions[e.b]), 1.0f);
    EXPECT_EQ(e.weight, 3 + m.positions[e.a].y + m.positions[e.b].y);
  }
  for (size_t f = 0; f < m.face_count(); ++f) EXPECT_LT(kiln::face_centroid(m, f).y, 0.99);
}

TEST(DeleteOp, NothingSelectedChangesNothing) {
  const Mesh cube = kiln::make_cube({1, 1, 1}, glm::ivec3(2));
  const Mesh m = run("mesh.delete", cube, nlohmann::json::object());
  EXPECT_EQ(m.corner_vertex, cube.corner_vertex);
  EXPECT_EQ(m.positions, cube.positions);
  const Mesh all =
      run("mesh.delete", run("mesh.select", cube, {{"mode", "all"}}), nlohmann::json::object());
  EXPECT_EQ(all.face_count(), 0u);
  EXPECT_EQ(all.vertex_count(), 0u);
  EXPECT_EQ(kiln::mesh_consistency_error(all), "");
}

}  // namespace
