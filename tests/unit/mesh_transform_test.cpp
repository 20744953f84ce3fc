#include <cmath>
#include <map>
#include <memory>
#include <utility>
#include <variant>

#include <gtest/gtest.h>

#include "baker/mesh/face_geometry.h"
#include "baker/mesh/primitives.h"
#include "baker/mesh/transform.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "support/op_harness.h"

namespace {

using kiln::face_area_vector;
using kiln::face_centroid;
using kiln::Mesh;

// Runs mesh.transform on `in` bound as its input "in" (hash {3, 4}). Pass the only handle to let
// the op transform the mesh in place, as the evaluator does for a last consumer.
std::shared_ptr<Mesh> run_transform(std::shared_ptr<Mesh> in, const nlohmann::json& overrides) {
  kiln::test::TestInputs inputs;
  inputs.add("in", std::move(in), {3, 4});
  return std::get<std::shared_ptr<Mesh>>(
      kiln::test::run_op("mesh.transform", overrides, inputs, "xf"));
}

void expect_near(glm::vec3 a, glm::vec3 b, float eps = 1e-5f) {
  EXPECT_NEAR(a.x, b.x, eps);
  EXPECT_NEAR(a.y, b.y, eps);
  EXPECT_NEAR(a.z, b.z, eps);
}

glm::vec3 apply(const glm::mat4& m, glm::vec3 p) {
  return glm::vec3(m * glm::vec4(p, 1.0f));
}

// For a convex mesh around `center`: faces CCW from outside, unit normals outward.
void expect_front_faces_outward(const Mesh& m, glm::dvec3 center) {
  for (size_t f = 0; f < m.face_count(); ++f) {
    const glm::dvec3 out = face_centroid(m, f) - center;
    // Newell's vector is translation invariant only for closed loops, which faces are.
    EXPECT_GT(glm::dot(face_area_vector(m, f), out), 0.0) << "face " << f;
    for (uint32_t i = m.face_begin[f]; i < m.face_begin[f + 1]; ++i) {
      EXPECT_NEAR(glm::length(m.corner_normal[i]), 1.0f, 1e-5f);
      EXPECT_GT(glm::dot(glm::dvec3(m.corner_normal[i]), out), 0.0) << "corner " << i;
    }
  }
}

bool closed_and_oriented(const Mesh& m) {
  std::map<std::pair<uint32_t, uint32_t>, int> edges;
  for (size_t f = 0; f < m.face_count(); ++f) {
    const uint32_t b = m.face_begin[f], k = m.face_size(f);
    for (uint32_t i = 0; i < k; ++i)
      ++edges[{m.corner_vertex[b + i], m.corner_vertex[b + (i + 1) % k]}];
  }
  for (const auto& [e, count] : edges)
    if (count != 1 || !edges.count({e.second, e.first})) return false;
  return true;
}

TEST(TrsMatrix, ScalesThenRotatesXYZThenTranslates) {
  const glm::mat4 s = kiln::trs_matrix({2, 3, 4}, {0, 0, 0}, {0, 0, 0});
  expect_near(apply(s, {1, 1, 1}), {2, 3, 4});
  // X first (+Y goes to +Z), then Y (+Z goes to +X). Y first would leave +Y
  // alone and X would then send it to +Z.
  const glm::mat4 r = kiln::trs_matrix({1, 1, 1}, {90, 90, 0}, {0, 0, 0});
  expect_near(apply(r, {0, 1, 0}), {1, 0, 0});
  const glm::mat4 z = kiln::trs_matrix({1, 1, 1}, {0, 0, 90}, {0, 0, 0});
  expect_near(apply(z, {1, 0, 0}), {0, 1, 0});
  const glm::mat4 all = kiln::trs_matrix({2, 1, 1}, {0, 0, 90}, {10, 20, 30});
  expect_near(apply(all, {1, 0, 0}), {10, 22, 30});
}

TEST(TransformMesh, MovesPositionsAndRotatesNormals) {
  Mesh m = kiln::make_cube({1, 1, 1}, glm::ivec3(1));
  const glm::mat4 t = kiln::trs_matrix({1, 1, 1}, {30, 45, 60}, {5, -2, 1});
  Mesh moved = m;
  kiln::transform_mesh(moved, t);
  for (size_t v = 0; v < m.vertex_count(); ++v)
    expect_near(moved.positions[v], apply(t, m.positions[v]));
  EXPECT_EQ(moved.corner_vertex, m.corner_vertex);  // a rotation keeps the winding
  EXPECT_EQ(moved.corner_uv0, m.corner_uv0);
  expect_front_faces_outward(moved, {5, -2, 1});
}

TEST(TransformMesh, NonUniformScaleUsesTheInverseTranspose) {
  // On an ellipsoid x^2/a^2 + y^2/b^2 + z^2/c^2 = 1 the normal is (x/a^2, y/b^2, z/c^2).
  Mesh m = kiln::make_sphere(1.0f, 16, 8);
  const glm::vec3 abc(1.0f, 3.0f, 0.5f);
  kiln::transform_mesh(m, kiln::trs_matrix(abc, {0, 0, 0}, {0, 0, 0}));
  for (size_t c = 0; c < m.corner_count(); ++c) {
    const glm::vec3 p = m.positions[m.corner_vertex[c]];
    expect_near(m.corner_normal[c], glm::normalize(p / (abc * abc)), 1e-4f);
  }
}

TEST(TransformMesh, MirroringFlipsWindingAndKeepsNormalsOutward) {
  const Mesh original = kiln::make_cube({1, 2, 3}, glm::ivec3(2));
  for (glm::vec3 scale : {glm::vec3(-1, 1, 1), glm::vec3(1, -2, 1), glm::vec3(-1, -1, -1)}) {
    Mesh m = original;
    kiln::transform_mesh(m, kiln::trs_matrix(scale, {10, 20, 30}, {1, 2, 3}));
    expect_front_faces_outward(m, {1, 2, 3});
    EXPECT_TRUE(closed_and_oriented(m));
    // Each face's corners, normals and UVs are the original ones in reverse order.
    for (size_t f = 0; f < m.face_count(); ++f) {
      const uint32_t b = m.face_begin[f], e = m.face_begin[f + 1];
      for (uint32_t i = b; i < e; ++i) {
        const uint32_t j = b + e - 1 - i;
        EXPECT_EQ(m.corner_vertex[i], original.corner_vertex[j]);
        EXPECT_EQ(m.corner_uv0[i], original.corner_uv0[j]);
      }
    }
  }
  // Mirroring twice is a rotation by 180 degrees: the winding stays.
  Mesh twice = original;
  kiln::transform_mesh(twice, kiln::trs_matrix({-1, -1, 1}, {0, 0, 0}, {0, 0, 0}));
  EXPECT_EQ(twice.corner_vertex, original.corner_vertex);
}

TEST(ReverseWinding, TwiceIsIdentity) {
  const Mesh original = kiln::make_sphere(1.0f, 5, 3);
  Mesh m = original;
  kiln::reverse_winding(m);
  EXPECT_NE(m.corner_vertex, original.corner_vertex);
  kiln::reverse_winding(m);
  EXPECT_EQ(m.corner_vertex, original.corner_vertex);
  EXPECT_EQ(m.corner_normal, original.corner_normal);
  EXPECT_EQ(m.corner_uv0, original.corner_uv0);
}

TEST(TransformOp, SpecHasDefaultsRangesAndDocs) {
  const kiln::OpSpec* spec = kiln::Registry::global().find("mesh.transform");
  ASSERT_NE(spec, nullptr);
  EXPECT_EQ(spec->version, 2);
  ASSERT_EQ(spec->inputs.size(), 1u);
  EXPECT_EQ(spec->inputs[0].name, "in");
  EXPECT_EQ(spec->inputs[0].type, kiln::ValueType::mesh);
  for (const kiln::ParamSpec& p : spec->params) {
    EXPECT_FALSE(p.default_value.is_null()) << p.name;
    EXPECT_FALSE(p.doc.empty()) << p.name;
    if (p.type == kiln::ParamType::Vec3) {
      EXPECT_TRUE(p.min && p.max) << p.name;
    }
  }
}

TEST(TransformOp, TransformsInPlace) {
  auto in = std::make_shared<Mesh>(kiln::make_sphere(1.0f, 8, 4));
  const Mesh* address = in.get();
  auto out = run_transform(
      std::move(in), {{"scale", {-2, 2, 2}}, {"rotate", {0, 90, 0}}, {"translate", {0, 5, 0}}});
  ASSERT_TRUE(out);
  EXPECT_EQ(out.get(), address);
  expect_front_faces_outward(*out, {0, 5, 0});
  EXPECT_NEAR(glm::length(out->positions[0] - glm::vec3(0, 7, 0)), 0.0f, 1e-5f);
}

TEST(TransformOp, ZeroScaleIsAnErrorOnTheScaleParameter) {
  auto in = std::make_shared<Mesh>(kiln::make_cube({1, 1, 1}, glm::ivec3(1)));
  try {
    run_transform(std::move(in), {{"scale", {1, 0, 1}}});
    FAIL() << "expected an OpError";
  } catch (const kiln::OpError& e) {
    EXPECT_EQ(e.param(), "scale");
  }
}

TEST(ReverseWinding, CarriesEveryCornerAttribute) {
  Mesh m = kiln::make_cube({1, 1, 1}, glm::ivec3(1));
  const size_t n = m.corner_count();
  m.corner_uv1.resize(n);
  m.corner_color.resize(n);
  m.corner_tangent.resize(n);
  for (size_t c = 0; c < n; ++c) {
    m.corner_uv1[c] = glm::vec2(float(c), 0);
    m.corner_color[c] = glm::vec4(float(c));
    m.corner_tangent[c] = glm::vec4(1, 0, 0, float(c));
  }
  const Mesh original = m;
  kiln::reverse_winding(m);
  for (size_t f = 0; f < m.face_count(); ++f) {
    const uint32_t b = m.face_begin[f], e = m.face_begin[f + 1];
    for (uint32_t i = b; i < e; ++i) {
      const uint32_t j = b + e - 1 - i;
      EXPECT_EQ(m.corner_uv1[i], original.corner_uv1[j]);
      EXPECT_EQ(m.corner_color[i], original.corner_color[j]);
      EXPECT_EQ(m.corner_tangent[i], original.corner_tangent[j]);
    }
  }
}

TEST(TransformMesh, TangentsRotateAndAMirrorFlipsTheirSign) {
  Mesh m = kiln::make_cube({1, 1, 1}, glm::ivec3(1));
  m.corner_tangent.assign(m.corner_count(), glm::vec4(1, 0, 0, 1));
  Mesh rotated = m;
  kiln::transform_mesh(rotated, kiln::trs_matrix({1, 1, 1}, {0, 0, 90}, {0, 0, 0}));
  for (const glm::vec4& t : rotated.corner_tangent) {
    expect_near(glm::vec3(t), {0, 1, 0});
    EXPECT_EQ(t.w, 1.0f);
  }
  Mesh mirrored = m;
  kiln::transform_mesh(mirrored, kiln::trs_matrix({-1, 1, 1}, {0, 0, 0}, {0, 0, 0}));
  for (const glm::vec4& t : mirrored.corner_tangent) {
    expect_near(glm::vec3(t), {-1, 0, 0});
    EXPECT_EQ(t.w, -1.0f);
  }
}

TEST(TransformOp, DefaultsLeaveTheMeshAsItIs) {
  const Mesh sphere = kiln::make_sphere(1.0f, 8, 4);
  auto out = run_transform(std::make_shared<Mesh>(sphere), nlohmann::json::object());
  EXPECT_EQ(out->positions, sphere.positions);
  EXPECT_EQ(out->corner_vertex, sphere.corner_vertex);
  // Normals are renormalised, as they always were: equal up to rounding.
  for (size_t c = 0; c < sphere.corner_count(); ++c)
    expect_near(out->corner_normal[c], sphere.corner_normal[c], 1e-6f);
}

TEST(TransformOp, SelectedMovesOnlyTheSelectedVertices) {
  Mesh cube = kiln::make_cube({2, 2, 2}, glm::ivec3(2));
  cube.vertex_selected.assign(cube.vertex_count(), 0);
  for (size_t v = 0; v < cube.vertex_count(); ++v)
    cube.vertex_selected[v] = cube.positions[v].y > 0.5f;
  auto out = run_transform(std::make_shared<Mesh>(cube),
                           {{"translate", {0, 3, 0}}, {"selection", "selected"}});
  for (size_t v = 0; v < cube.vertex_count(); ++v)
    expect_near(out->positions[v],
                cube.positions[v] + glm::vec3(0, cube.vertex_selected[v] ? 3.0f : 0.0f, 0));
  EXPECT_EQ(out->corner_vertex, cube.corner_vertex);
  // With nothing selected, nothing moves.
  auto none = run_transform(std::make_shared<Mesh>(kiln::make_cube({2, 2, 2}, glm::ivec3(2))),
                            {{"translate", {0, 3, 0}}, {"selection", "selected"}});
  EXPECT_EQ(none->positions, kiln::make_cube({2, 2, 2}, glm::ivec3(2)).positions);
}

TEST(TransformOp, RotatesAndScalesAboutThePivot) {
  const Mesh cube = kiln::make_cube({1, 1, 1}, glm::ivec3(1));
  auto out =
      run_transform(std::make_shared<Mesh>(cube),
                    {{"rotate", {0, 0, 90}}, {"scale", {2, 2, 2}}, {"pivot", {0.5, 0.5, 0.5}}});
  // The corner at the pivot stays; the others move about it.
  for (size_t v = 0; v < cube.vertex_count(); ++v) {
    const glm::vec3 d = cube.positions[v] - glm::vec3(0.5f);
    expect_near(out->positions[v], glm::vec3(0.5f) + 2.0f * glm::vec3(-d.y, d.x, d.z));
  }
  // bounds_center: a cube moved away from the origin scales in place.
  Mesh away = cube;
  kiln::transform_mesh(away, kiln::trs_matrix({1, 1, 1}, {0, 0, 0}, {10, 0, 0}));
  auto scaled = run_transform(std::make_shared<Mesh>(away),
                              {{"scale", {3, 3, 3}}, {"pivot_mode", "bounds_center"}});
  for (size_t v = 0; v < away.vertex_count(); ++v)
    expect_near(scaled->positions[v],
                glm::vec3(10, 0, 0) + 3.0f * (away.positions[v] - glm::vec3(10, 0, 0)));
}

}  // namespace
