#include <cmath>
#include <memory>
#include <variant>

#include <gtest/gtest.h>

#include "baker/mesh/deform.h"
#include "baker/mesh/face_geometry.h"
#include "baker/mesh/primitives.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "baker/texture/texture.h"
#include "support/mesh_fixtures.h"
#include "support/op_harness.h"

namespace {

using kiln::Mesh;

Mesh run(const char* op, const Mesh& in, const nlohmann::json& overrides) {
  return kiln::test::run_mesh_op(op, in, overrides);
}

Mesh run_displace(const Mesh& in, const kiln::Texture& tex, const nlohmann::json& overrides) {
  kiln::test::TestInputs inputs;
  inputs.add("in", std::make_shared<Mesh>(in));
  inputs.add("texture", std::make_shared<kiln::Texture>(tex));
  return *std::get<std::shared_ptr<Mesh>>(kiln::test::run_op("mesh.displace", overrides, inputs));
}

kiln::Texture flat_texture(float value) {
  kiln::Texture t(4, 4);
  for (uint16_t& c : t.rgba) c = kiln::to_unorm16(value);
  return t;
}

// Selects the vertices with y > 0 (and the faces they cover).
Mesh upper_half_selected(Mesh m) {
  m.vertex_selected.assign(m.vertex_count(), 0);
  for (size_t v = 0; v < m.vertex_count(); ++v) m.vertex_selected[v] = m.positions[v].y > 0.0f;
  return m;
}

using kiln::test::expect_unit_normals;

TEST(Bend, ZeroAngleIsIdentity) {
  const Mesh cube = kiln::make_cube({1, 2, 1}, glm::ivec3(3));
  const Mesh m = run("mesh.bend", cube, {{"angle", 0}});
  EXPECT_EQ(m.positions, cube.positions);
  EXPECT_EQ(m.corner_normal, cube.corner_normal);
}

TEST(Bend, TheAxisLineBecomesAnArcOfTheAngle) {
  // A thin column along Y from -1 to 1, bent by 90 degrees over [0, 1]
  // towards +X: radius 1/(pi/2); the top lands at (R, R) and points along +X.
  Mesh col = kiln::make_cube({0.01f, 2.0f, 0.01f}, glm::ivec3(8));
  const Mesh m = run("mesh.bend", col, {{"angle", 90}, {"range", {0, 1}}});
  const float r = 1.0f / (3.14159265f / 2.0f);
  for (size_t v = 0; v < col.vertex_count(); ++v) {
    const glm::vec3 p = col.positions[v], q = m.positions[v];
    if (p.y <= 0.0f) {
      EXPECT_EQ(q, p);  // below the range: untouched
    } else if (p.y == 1.0f) {
      // Arc end: along the radial direction from the centre (R, 0): offset x
      // moves inwards towards the centre, as a shorter radius.
      EXPECT_NEAR(q.x, r - (r - p.x) * 0.0f, 1e-4f) << v;
      EXPECT_NEAR(q.y, (r - p.x), 1e-4f) << v;
      EXPECT_EQ(q.z, p.z);
    }
    // Every bent point keeps its distance to the arc centre line.
    if (p.y > 0.0f && p.y <= 1.0f) {
      EXPECT_NEAR(glm::length(glm::vec2(q.x - r, q.y)), r - p.x, 1e-4f) << v;
    }
  }
  expect_unit_normals(m);
  // The top cap's normal turned from +Y to +X.
  for (size_t c = 0; c < m.corner_count(); ++c)
    if (col.corner_normal[c].y == 1.0f) {
      EXPECT_NEAR(glm::length(m.corner_normal[c] - glm::vec3(1, 0, 0)), 0.0f, 1e-4f);
    }
}

TEST(Bend, SameAxisTwiceIsAnError) {
  const Mesh cube = kiln::make_cube({1, 1, 1}, glm::ivec3(1));
  try {
    run("mesh.bend", cube, {{"axis", "x"}, {"toward", "x"}});
    FAIL() << "expected an OpError";
  } catch (const kiln::OpError& e) {
    EXPECT_EQ(e.param(), "toward");
  }
  EXPECT_THROW(run("mesh.bend", cube, {{"range", {1, 1}}}), kiln::OpError);
}

TEST(Twist, KeepsDistancesToTheAxisAndHeights) {
  const Mesh cube = kiln::make_cube({1, 2, 1}, glm::ivec3(4));
  const Mesh m = run("mesh.twist", cube, {{"degrees_per_unit", 45}});
  bool moved = false;
  for (size_t v = 0; v < cube.vertex_count(); ++v) {
    const glm::vec3 p = cube.positions[v], q = m.positions[v];
    EXPECT_FLOAT_EQ(q.y, p.y);
    EXPECT_NEAR(std::hypot(q.x, q.z), std::hypot(p.x, p.z), 1e-5f);
    // Rotated by 45 degrees per unit of height, counter-clockwise from +Y.
    const float want = std::atan2(p.x, p.z) + 3.14159265f / 4.0f * p.y;
    if (std::hypot(p.x, p.z) > 1e-3f) {
      EXPECT_NEAR(std::remainder(std::atan2(q.x, q.z) - want, 2.0f * 3.14159265f), 0.0f, 1e-4f);
    }
    moved |= glm::length(q - p) > 0.1f;
  }
  EXPECT_TRUE(moved);
  expect_unit_normals(m);
}

TEST(Twist, NormalsFollowTheSurface) {
  // A sphere twisted about Y maps onto itself: normals must stay radial.
  const Mesh sphere = kiln::make_sphere(1.0f, 24, 12);
  const Mesh m = run("mesh.twist", sphere, {{"degrees_per_unit", 60}});
  for (size_t c = 0; c < m.corner_count(); ++c) {
    const glm::vec3 p = m.positions[m.corner_vertex[c]];
    EXPECT_NEAR(glm::length(p), 1.0f, 1e-5f);
    EXPECT_NEAR(glm::length(m.corner_normal[c] - p), 0.0f, 1e-3f) << c;
  }
}

TEST(Twist, OnlyTheSelectionMoves) {
  const Mesh cube = upper_half_selected(kiln::make_cube({1, 2, 1}, glm::ivec3(4)));
  const Mesh m = run("mesh.twist", cube, {{"selection", "selected"}});
  for (size_t v = 0; v < cube.vertex_count(); ++v)
    if (cube.positions[v].y <= 0.0f) {
      EXPECT_EQ(m.positions[v], cube.positions[v]);
    }
  EXPECT_NE(m.positions, cube.positions);
  // Nothing selected: nothing moves.
  const Mesh none =
      run("mesh.twist", kiln::make_cube({1, 2, 1}, glm::ivec3(4)), {{"selection", "selected"}});
  EXPECT_EQ(none.positions, kiln::make_cube({1, 2, 1}, glm::ivec3(4)).positions);
}

TEST(Noise, GradientNoiseIsZeroOnTheLatticeAndBounded) {
  double lo = 0.0, hi = 0.0;
  for (int i = 0; i < 2000; ++i) {
    const glm::dvec3 p(i * 0.173, i * 0.311 - 50.0, i * 0.057);
    const double n = kiln::gradient_noise3(p, 5);
    lo = std::min(lo, n);
    hi = std::max(hi, n);
  }
  EXPECT_LT(lo, -0.3);
  EXPECT_GT(hi, 0.3);
  EXPECT_GE(lo, -1.5);
  EXPECT_LE(hi, 1.5);
  EXPECT_EQ(kiln::gradient_noise3({3, -2, 7}, 5), 0.0);
  EXPECT_NE(kiln::gradient_noise3({0.5, 0.5, 0.5}, 5), kiln::gradient_noise3({0.5, 0.5, 0.5}, 6));
}

TEST(Noise, AlongNormalsIsRadialOnASphereAndReproducible) {
  const Mesh sphere = kiln::make_sphere(1.0f, 32, 16);
  const Mesh a = run("mesh.noise", sphere, {{"amplitude", 0.2}, {"seed", 3}});
  const Mesh b = run("mesh.noise", sphere, {{"amplitude", 0.2}, {"seed", 3}});
  const Mesh c = run("mesh.noise", sphere, {{"amplitude", 0.2}, {"seed", 4}});
  EXPECT_EQ(a.positions, b.positions);
  EXPECT_NE(a.positions, c.positions);
  double spread = 0.0;
  for (size_t v = 0; v < sphere.vertex_count(); ++v) {
    const glm::vec3 p = sphere.positions[v], q = a.positions[v];
    EXPECT_NEAR(glm::length(glm::cross(p, q)), 0.0f, 1e-5f);  // moved along the radius
    EXPECT_LE(std::abs(glm::length(q) - 1.0f), 0.2f * 1.5f);
    spread = std::max(spread, double(std::abs(glm::length(q) - 1.0f)));
  }
  EXPECT_GT(spread, 0.02);
  expect_unit_normals(a);
}

TEST(Noise, PerAxisMovesEachAxisByItsFactor) {
  const Mesh cube = kiln::make_cube({1, 1, 1}, glm::ivec3(4));
  const Mesh m =
      run("mesh.noise", cube, {{"direction", "axes"}, {"axes", {0, 1, 0}}, {"amplitude", 0.3}});
  bool moved = false;
  for (size_t v = 0; v < cube.vertex_count(); ++v) {
    EXPECT_EQ(m.positions[v].x, cube.positions[v].x);
    EXPECT_EQ(m.positions[v].z, cube.positions[v].z);
    moved |= m.positions[v].y != cube.positions[v].y;
  }
  EXPECT_TRUE(moved);
  EXPECT_EQ(run("mesh.noise", cube, {{"amplitude", 0}}).positions, cube.positions);
}

TEST(Displace, MovesAlongNormalsByAmountTimesValueOffset) {
  const Mesh sphere = kiln::make_sphere(0.5f, 16, 8);
  const Mesh m = run_displace(sphere, flat_texture(1.0f), {{"amount", 0.2}, {"midpoint", 0.5}});
  for (size_t v = 0; v < m.vertex_count(); ++v)
    EXPECT_NEAR(glm::length(m.positions[v]), 0.6f, 1e-5f) << v;
  // Radial displacement of a sphere keeps the normals radial.
  for (size_t c = 0; c < m.corner_count(); ++c)
    EXPECT_NEAR(glm::length(m.corner_normal[c] - m.positions[m.corner_vertex[c]] / 0.6f), 0.0f,
                1e-4f);
  const Mesh still = run_displace(sphere, flat_texture(0.5f), {{"amount", 0.2}, {"midpoint", 0.5}});
  for (size_t v = 0; v < m.vertex_count(); ++v)
    EXPECT_NEAR(glm::length(still.positions[v] - sphere.positions[v]), 0.0f, 1e-4f);
}

TEST(Displace, ReadsTheTextureAtTheCornerUVs) {
  // Left half of the texture black, right half white, on a cube side whose
  // UVs span it: the u < 0.5 vertices sink, the u > 0.5 ones rise.
  kiln::Texture t(64, 64);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x)
      for (int k = 0; k < 4; ++k) t.pixel(x, y)[k] = x < 32 ? 0 : 65535;
  Mesh quad;
  quad.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  quad.add_face({0, 1, 2, 3}, {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}},
                {{0.1f, 0.9f}, {0.9f, 0.9f}, {0.9f, 0.1f}, {0.1f, 0.1f}});
  const Mesh m = run_displace(quad, t, {{"amount", 1.0}, {"midpoint", 0.5}});
  EXPECT_NEAR(m.positions[0].z, -0.5f, 1e-5f);
  EXPECT_NEAR(m.positions[1].z, 0.5f, 1e-5f);
  EXPECT_NEAR(m.positions[2].z, 0.5f, 1e-5f);
  EXPECT_NEAR(m.positions[3].z, -0.5f, 1e-5f);
  expect_unit_normals(m);
  // The face tilted about Y; its normals turned with it.
  const glm::vec3 n = kiln::face_normal(m, 0);
  for (const glm::vec3& cn : m.corner_normal) EXPECT_NEAR(glm::length(cn - n), 0.0f, 1e-5f);
}

TEST(Displace, SelectedOnlyAndMeanOverCorners) {
  const Mesh cube = upper_half_selected(kiln::make_cube({1, 1, 1}, glm::ivec3(2)));
  const Mesh m = run_displace(cube, flat_texture(1.0f),
                              {{"amount", 1.0}, {"midpoint", 0.0}, {"selection", "selected"}});
  for (size_t v = 0; v < cube.vertex_count(); ++v) {
    if (cube.positions[v].y <= 0.0f) {
      EXPECT_EQ(m.positions[v], cube.positions[v]);
    } else {
      EXPECT_NEAR(glm::length(m.positions[v] - cube.positions[v]), 1.0f, 1e-5f);
    }
  }
}

}  // namespace
