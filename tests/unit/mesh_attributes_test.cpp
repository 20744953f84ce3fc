#include <cmath>
#include <memory>
#include <variant>

#include <gtest/gtest.h>

#include "baker/mesh/face_geometry.h"
#include "baker/mesh/primitives.h"
#include "baker/mesh/select.h"
#include "baker/mesh/transform.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "support/mesh_fixtures.h"
#include "support/op_harness.h"

namespace {

using kiln::Mesh;

Mesh run(const char* op, const Mesh& in, const nlohmann::json& overrides) {
  return kiln::test::run_mesh_op(op, in, overrides);
}

// The cube with its top side (normal +Y) selected.
Mesh cube_with_top_selected(int segments) {
  Mesh m = kiln::make_cube({1, 1, 1}, glm::ivec3(segments));
  m.face_selected.assign(m.face_count(), 0);
  for (size_t f = 0; f < m.face_count(); ++f)
    m.face_selected[f] = kiln::face_normal(m, f).y > 0.99f;
  kiln::sync_selection_from_faces(m);
  return m;
}

TEST(UvProject, PlanarMapsTheProjectedBoundsToTheUnitSquare) {
  Mesh sphere = kiln::make_sphere(1.0f, 16, 8);
  kiln::transform_mesh(sphere, kiln::trs_matrix({2, 1, 3}, {0, 0, 0}, {4, 5, 6}));
  for (const char* axis : {"x", "y", "z"}) {
    const Mesh m = run("mesh.uvproject", sphere, {{"mode", "planar"}, {"axis", axis}});
    glm::vec2 lo(1e9f), hi(-1e9f);
    for (const glm::vec2& uv : m.corner_uv0) lo = glm::min(lo, uv), hi = glm::max(hi, uv);
    EXPECT_NEAR(lo.x, 0.0f, 1e-5f) << axis;
    EXPECT_NEAR(lo.y, 0.0f, 1e-5f) << axis;
    EXPECT_NEAR(hi.x, 1.0f, 1e-5f) << axis;
    EXPECT_NEAR(hi.y, 1.0f, 1e-5f) << axis;
  }
  // Along Z: u follows X, v runs down as Y goes up.
  const Mesh z = run("mesh.uvproject", sphere, {{"axis", "z"}});
  for (size_t c = 0; c < z.corner_count(); ++c) {
    const glm::vec3 p = z.positions[z.corner_vertex[c]];
    EXPECT_NEAR(z.corner_uv0[c].x, (p.x - 2.0f) / 4.0f, 1e-5f);
    EXPECT_NEAR(z.corner_uv0[c].y, (6.0f - p.y) / 2.0f, 1e-5f);
  }
  // Scale and offset apply after the fit.
  const Mesh so =
      run("mesh.uvproject", sphere, {{"axis", "z"}, {"scale", {2, 3}}, {"offset", {0.5, -1}}});
  for (size_t c = 0; c < z.corner_count(); ++c)
    EXPECT_NEAR(
        glm::length(so.corner_uv0[c] - (z.corner_uv0[c] * glm::vec2(2, 3) + glm::vec2(0.5f, -1))),
        0.0f, 1e-5f);
}

TEST(UvProject, BoxProjectsEachSideAlongItsNormal) {
  const Mesh cube = kiln::make_cube({2, 2, 2}, glm::ivec3(2));
  const Mesh m = run("mesh.uvproject", cube, {{"mode", "box"}});
  for (size_t f = 0; f < m.face_count(); ++f) {
    // Each quad of a 2 x 2 side covers a quarter of the unit square.
    glm::vec2 lo(1e9f), hi(-1e9f);
    for (uint32_t c = m.face_begin[f]; c < m.face_begin[f + 1]; ++c)
      lo = glm::min(lo, m.corner_uv0[c]), hi = glm::max(hi, m.corner_uv0[c]);
    EXPECT_NEAR(hi.x - lo.x, 0.5f, 1e-6f) << f;
    EXPECT_NEAR(hi.y - lo.y, 0.5f, 1e-6f) << f;
  }
}

TEST(UvProject, CylindricalAndSphericalWrapAcrossTheSeam) {
  const int segments = 12;
  Mesh sphere = kiln::make_sphere(1.0f, segments, 6);
  // Turn it so no vertex sits exactly on the seam.
  kiln::transform_mesh(sphere, kiln::trs_matrix({1, 1, 1}, {0, 7, 0}, {0, 0, 0}));
  for (const char* mode : {"cylindrical", "spherical"}) {
    const Mesh m = run("mesh.uvproject", sphere, {{"mode", mode}});
    int straddling = 0;
    for (size_t f = 0; f < m.face_count(); ++f) {
      float lo = 1e9f, hi = -1e9f;
      for (uint32_t c = m.face_begin[f]; c < m.face_begin[f + 1]; ++c)
        lo = std::min(lo, m.corner_uv0[c].x), hi = std::max(hi, m.corner_uv0[c].x);
      EXPECT_LE(hi - lo, 1.0f / segments + 1e-5f) << mode << " face " << f;
      EXPECT_GE(lo, 0.0f);
      EXPECT_LT(lo, 1.0f);
      straddling += hi > 1.0f;
    }
    EXPECT_EQ(straddling, 6) << mode;  // one face per band
  }
  const Mesh s = run("mesh.uvproject", sphere, {{"mode", "spherical"}});
  for (size_t c = 0; c < s.corner_count(); ++c) {
    const float y = s.positions[s.corner_vertex[c]].y;
    EXPECT_NEAR(s.corner_uv0[c].y, std::acos(std::clamp(y, -1.0f, 1.0f)) / 3.14159265f, 1e-5f);
  }
}

TEST(UvProject, OnlySelectedFaces) {
  const Mesh cube = cube_with_top_selected(2);
  const Mesh m = run("mesh.uvproject", cube, {{"selection", "selected"}, {"scale", {5, 5}}});
  for (size_t f = 0; f < m.face_count(); ++f) {
    for (uint32_t c = m.face_begin[f]; c < m.face_begin[f + 1]; ++c) {
      const glm::vec3 p = m.positions[m.corner_vertex[c]];
      if (cube.face_selected[f]) {
        // Along Y: u follows X, v follows Z, the unit cube's bounds fitted then scaled by 5.
        EXPECT_NEAR(glm::length(m.corner_uv0[c] - 5.0f * glm::vec2(p.x + 0.5f, p.z + 0.5f)), 0.0f,
                    1e-5f);
      } else {
        EXPECT_EQ(m.corner_uv0[c], cube.corner_uv0[c]);
      }
    }
  }
}

TEST(Flip, TwiceIsIdentityAndOnceTurnsFacesInward) {
  Mesh sphere = kiln::make_sphere(1.0f, 8, 5);
  sphere.corner_tangent.assign(sphere.corner_count(), glm::vec4(1, 0, 0, 1));
  sphere.corner_color.assign(sphere.corner_count(), glm::vec4(0.5f));
  for (size_t c = 0; c < sphere.corner_count(); ++c) sphere.corner_color[c].r = float(c);
  const Mesh once = run("mesh.flip", sphere, nlohmann::json::object());
  for (size_t f = 0; f < once.face_count(); ++f) {
    EXPECT_LT(glm::dot(kiln::face_area_vector(once, f), kiln::face_centroid(once, f)), 0.0);
    const uint32_t b = once.face_begin[f], e = once.face_begin[f + 1];
    for (uint32_t c = b; c < e; ++c) {
      const uint32_t o = b + e - 1 - c;
      EXPECT_EQ(once.corner_normal[c], -sphere.corner_normal[o]);
      EXPECT_EQ(once.corner_color[c], sphere.corner_color[o]);
      EXPECT_EQ(once.corner_tangent[c].w, -1.0f);
    }
  }
  const Mesh twice = run("mesh.flip", once, nlohmann::json::object());
  EXPECT_EQ(twice.corner_vertex, sphere.corner_vertex);
  EXPECT_EQ(twice.corner_normal, sphere.corner_normal);
  EXPECT_EQ(twice.corner_uv0, sphere.corner_uv0);
  EXPECT_EQ(twice.corner_tangent, sphere.corner_tangent);
  EXPECT_EQ(twice.corner_color, sphere.corner_color);
}

TEST(Flip, OnlySelectedFaces) {
  const Mesh cube = cube_with_top_selected(2);
  const Mesh m = run("mesh.flip", cube, {{"selection", "selected"}});
  for (size_t f = 0; f < m.face_count(); ++f) {
    const bool reversed = glm::dot(kiln::face_normal(m, f), kiln::face_normal(cube, f)) < -0.99f;
    EXPECT_EQ(reversed, cube.face_selected[f] != 0) << f;
    const glm::vec3 n = m.corner_normal[m.face_begin[f]];
    EXPECT_EQ(n, cube.face_selected[f] ? glm::vec3(0, -1, 0) : cube.corner_normal[m.face_begin[f]]);
  }
  const Mesh none =
      run("mesh.flip", kiln::make_cube({1, 1, 1}, glm::ivec3(2)), {{"selection", "selected"}});
  EXPECT_EQ(none.corner_vertex, kiln::make_cube({1, 1, 1}, glm::ivec3(2)).corner_vertex);
}

TEST(Material, SetsTheSlotOfTheSelection) {
  const Mesh cube = cube_with_top_selected(2);
  const Mesh m = run("mesh.material", cube, {{"slot", 7}, {"selection", "selected"}});
  for (size_t f = 0; f < m.face_count(); ++f)
    EXPECT_EQ(m.face_material[f], cube.face_selected[f] ? 7u : 0u);
  const Mesh all = run("mesh.material", cube, {{"slot", 2}});
  for (uint32_t s : all.face_material) EXPECT_EQ(s, 2u);
}

TEST(Color, StoresTheColourLinearOnTheSelectedFaces) {
  const Mesh cube = cube_with_top_selected(1);
  const Mesh m =
      run("mesh.color", cube, {{"color", {0.5, 1.0, 0.0, 0.25}}, {"selection", "selected"}});
  ASSERT_EQ(m.corner_color.size(), m.corner_count());
  for (size_t f = 0; f < m.face_count(); ++f)
    for (uint32_t c = m.face_begin[f]; c < m.face_begin[f + 1]; ++c) {
      if (!cube.face_selected[f]) {
        EXPECT_EQ(m.corner_color[c], glm::vec4(1.0f));
        continue;
      }
      EXPECT_NEAR(m.corner_color[c].r, 0.21404f, 1e-4f);  // sRGB 0.5 in linear light
      EXPECT_NEAR(m.corner_color[c].g, 1.0f, 1e-6f);
      EXPECT_NEAR(m.corner_color[c].b, 0.0f, 1e-6f);
      EXPECT_EQ(m.corner_color[c].a, 0.25f);
    }
}

}  // namespace
