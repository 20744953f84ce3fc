#include <cmath>
#include <memory>
#include <string>
#include <variant>

#include <gtest/gtest.h>

#include "baker/mesh/combine.h"
#include "baker/mesh/face_geometry.h"
#include "baker/mesh/primitives.h"
#include "baker/mesh/transform.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "support/mesh_fixtures.h"
#include "support/op_harness.h"

namespace {

using kiln::Mesh;

Mesh run(const char* op, const std::vector<Mesh>& in, const nlohmann::json& overrides) {
  return kiln::test::run_mesh_op(op, in, overrides);
}

void expect_same(const Mesh& a, const Mesh& b) {
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_EQ(a.face_begin, b.face_begin);
  EXPECT_EQ(a.corner_vertex, b.corner_vertex);
  EXPECT_EQ(a.corner_normal, b.corner_normal);
  EXPECT_EQ(a.corner_tangent, b.corner_tangent);
  EXPECT_EQ(a.corner_uv0, b.corner_uv0);
  EXPECT_EQ(a.face_material, b.face_material);
}

// Faces CCW from outside and normals outward, for a mesh convex about `center`.
void expect_front_faces_outward(const Mesh& m, glm::dvec3 center) {
  for (size_t f = 0; f < m.face_count(); ++f) {
    const glm::dvec3 out = kiln::face_centroid(m, f) - center;
    EXPECT_GT(glm::dot(kiln::face_area_vector(m, f), out), 0.0) << "face " << f;
    for (uint32_t c = m.face_begin[f]; c < m.face_begin[f + 1]; ++c)
      EXPECT_GT(glm::dot(glm::dvec3(m.corner_normal[c]), out), 0.0) << "corner " << c;
  }
}

TEST(Merge, OneInputIsIdentity) {
  const Mesh cube = kiln::make_cube({1, 2, 3}, glm::ivec3(2));
  expect_same(run("mesh.merge", {cube}, nlohmann::json::object()), cube);
}

TEST(Merge, TwoInputsSumTheCountsAndOffsetIndices) {
  Mesh cube = kiln::make_cube({1, 1, 1}, glm::ivec3(1));
  cube.creases = {{0, 1, 2.0f}};
  Mesh sphere = kiln::make_sphere(1.0f, 8, 4);
  for (uint32_t& m : sphere.face_material) m = 3;
  sphere.creases = {{1, 2, 5.0f}};
  const Mesh m = run("mesh.merge", {cube, sphere}, nlohmann::json::object());
  EXPECT_EQ(kiln::mesh_consistency_error(m), "");
  EXPECT_EQ(m.vertex_count(), cube.vertex_count() + sphere.vertex_count());
  EXPECT_EQ(m.face_count(), cube.face_count() + sphere.face_count());
  EXPECT_EQ(m.corner_count(), cube.corner_count() + sphere.corner_count());
  const uint32_t vb = uint32_t(cube.vertex_count());
  for (size_t c = 0; c < sphere.corner_count(); ++c) {
    EXPECT_EQ(m.corner_vertex[cube.corner_count() + c], sphere.corner_vertex[c] + vb);
    EXPECT_EQ(m.corner_uv0[cube.corner_count() + c], sphere.corner_uv0[c]);
  }
  for (size_t f = 0; f < m.face_count(); ++f)
    EXPECT_EQ(m.face_material[f], f < cube.face_count() ? 0u : 3u);
  ASSERT_EQ(m.creases.size(), 2u);
  EXPECT_EQ(m.creases[1].a, 1 + vb);
  EXPECT_EQ(m.creases[1].b, 2 + vb);
}

TEST(Merge, AttributesMissingFromSomeInputsGetDefaults) {
  Mesh tri;
  tri.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  tri.add_face({0, 1, 2}, {}, {});
  Mesh cube = kiln::make_cube({1, 1, 1}, glm::ivec3(1));
  cube.corner_color.assign(cube.corner_count(), glm::vec4(0.5f));
  cube.face_selected.assign(cube.face_count(), 1);
  const Mesh m = run("mesh.merge", {tri, cube}, nlohmann::json::object());
  EXPECT_EQ(kiln::mesh_consistency_error(m), "");
  for (int c = 0; c < 3; ++c) {
    EXPECT_EQ(m.corner_normal[c], glm::vec3(0, 0, 1));  // the triangle's face normal
    EXPECT_EQ(m.corner_uv0[c], glm::vec2(0));
    EXPECT_EQ(m.corner_color[c], glm::vec4(1));
  }
  EXPECT_EQ(m.corner_color[3], glm::vec4(0.5f));
  EXPECT_EQ(m.face_selected[0], 0);
  EXPECT_EQ(m.face_selected[1], 1);
}

TEST(Multiply, NCopiesHaveNTimesTheFacesEachMovedKSteps) {
  const Mesh cube = kiln::make_cube({1, 1, 1}, glm::ivec3(2));
  const int n = 5;
  const Mesh m = run("mesh.multiply", {cube},
                     {{"copies", n},
                      {"translate", {2, 0, 0}},
                      {"rotate", {0, 30, 0}},
                      {"scale", {1.1, 1.1, 1.1}}});
  EXPECT_EQ(kiln::mesh_consistency_error(m), "");
  EXPECT_EQ(m.face_count(), n * cube.face_count());
  EXPECT_EQ(m.vertex_count(), n * cube.vertex_count());
  const glm::mat4 step = kiln::trs_matrix({1.1f, 1.1f, 1.1f}, {0, 30, 0}, {2, 0, 0});
  glm::mat4 acc(1.0f);
  for (int k = 0; k < n; ++k) {
    for (size_t v = 0; v < cube.vertex_count(); ++v) {
      const glm::vec3 want(acc * glm::vec4(cube.positions[v], 1.0f));
      EXPECT_NEAR(glm::length(m.positions[k * cube.vertex_count() + v] - want), 0.0f, 1e-4f);
    }
    acc = step * acc;
  }
}

TEST(Multiply, TooManyFacesIsAnErrorOnCopies) {
  const Mesh big = kiln::make_cube({1, 1, 1}, glm::ivec3(200));  // 240000 faces
  try {
    run("mesh.multiply", {big}, {{"copies", 4000}});
    FAIL() << "expected an OpError";
  } catch (const kiln::OpError& e) {
    EXPECT_EQ(e.param(), "copies");
    // Counted from the input before any copy is made: 960000000 faces.
    const std::string msg = e.what();
    EXPECT_NE(msg.find("960000000 faces"), std::string::npos) << msg;
    EXPECT_NE(msg.find("--max-faces"), std::string::npos) << msg;
  }
}

TEST(Mirror, TwiceIsIdentity) {
  Mesh cube = kiln::make_cube({1, 2, 3}, glm::ivec3(2));
  cube.corner_tangent.assign(cube.corner_count(), glm::vec4(0.6f, 0.8f, 0, 1));
  kiln::transform_mesh(cube, kiln::trs_matrix({1, 1, 1}, {10, 20, 30}, {1, 2, 3}));
  for (const char* axis : {"x", "y", "z"}) {
    const Mesh once = run("mesh.mirror", {cube}, {{"axis", axis}});
    EXPECT_NE(once.positions, cube.positions);
    expect_same(run("mesh.mirror", {once}, {{"axis", axis}}), cube);
  }
}

TEST(Mirror, KeepsFacesFrontAndCanMergeWithTheOriginal) {
  Mesh cube = kiln::make_cube({1, 1, 1}, glm::ivec3(2));
  kiln::transform_mesh(cube, kiln::trs_matrix({1, 1, 1}, {0, 0, 0}, {2, 0, 0}));
  const Mesh m = run("mesh.mirror", {cube}, {{"axis", "x"}});
  expect_front_faces_outward(m, {-2, 0, 0});
  const Mesh both = run("mesh.mirror", {cube}, {{"axis", "x"}, {"merge", true}});
  EXPECT_EQ(both.face_count(), 2 * cube.face_count());
  for (size_t v = 0; v < cube.vertex_count(); ++v) {
    EXPECT_EQ(both.positions[v], cube.positions[v]);
    EXPECT_EQ(both.positions[cube.vertex_count() + v], m.positions[v]);
  }
}

TEST(Center, PutsTheBoundsCentreAtTheOrigin) {
  Mesh sphere = kiln::make_sphere(1.0f, 7, 5);  // odd segments: not symmetric in X
  kiln::transform_mesh(sphere, kiln::trs_matrix({1, 2, 3}, {0, 0, 0}, {5, -3, 8}));
  const Mesh m = run("mesh.center", {sphere}, nlohmann::json::object());
  EXPECT_NEAR(glm::length(kiln::mesh_center(m, kiln::CenterMode::bounds)), 0.0, 1e-5);
  const Mesh c = run("mesh.center", {sphere}, {{"mode", "centroid"}});
  EXPECT_NEAR(glm::length(kiln::mesh_center(c, kiln::CenterMode::centroid)), 0.0, 1e-5);
  EXPECT_GT(glm::length(kiln::mesh_center(c, kiln::CenterMode::bounds)), 1e-3);
  // Only the flagged axes move.
  const Mesh y = run("mesh.center", {sphere}, {{"x", false}, {"z", false}});
  for (size_t v = 0; v < sphere.vertex_count(); ++v) {
    EXPECT_EQ(y.positions[v].x, sphere.positions[v].x);
    EXPECT_EQ(y.positions[v].z, sphere.positions[v].z);
    EXPECT_NEAR(y.positions[v].y, sphere.positions[v].y + 3.0f, 1e-5f);
  }
}

}  // namespace
