#include <cmath>
#include <memory>
#include <variant>

#include <gtest/gtest.h>

#include "baker/mesh/face_geometry.h"
#include "baker/mesh/primitives.h"
#include "baker/mesh/triangulate.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "support/op_harness.h"

namespace {

using kiln::Mesh;

Mesh run_triangulate(const Mesh& in) {
  kiln::test::TestInputs inputs;
  inputs.add("in", std::make_shared<Mesh>(in));
  return *std::get<std::shared_ptr<Mesh>>(
      kiln::test::run_op("mesh.triangulate", nlohmann::json::object(), inputs));
}

double total_area(const Mesh& m) {
  double a = 0.0;
  for (size_t f = 0; f < m.face_count(); ++f) a += glm::length(kiln::face_area_vector(m, f));
  return a;
}

// One planar polygon in the XY plane, counter-clockwise seen from +Z.
Mesh polygon(const std::vector<glm::vec2>& pts) {
  Mesh m;
  for (glm::vec2 p : pts) m.positions.push_back({p, 0.0f});
  for (uint32_t i = 0; i < pts.size(); ++i) {
    m.corner_vertex.push_back(i);
    m.corner_uv0.push_back(pts[i]);
  }
  m.face_begin.push_back(uint32_t(pts.size()));
  m.face_material.push_back(4);
  return m;
}

// Every face is a triangle wound counter-clockwise seen from +Z, with area.
void expect_front_triangles(const Mesh& m) {
  for (size_t f = 0; f < m.face_count(); ++f) {
    ASSERT_EQ(m.face_size(f), 3u);
    EXPECT_GT(kiln::face_area_vector(m, f).z, 1e-9) << "triangle " << f;
  }
}

TEST(Triangulate, KeepsTheAreaAndMakesOnlyTriangles) {
  Mesh cube = kiln::make_cube({1, 2, 3}, glm::ivec3(3));
  Mesh sphere = kiln::make_sphere(1.0f, 24, 12);
  for (const Mesh* in : {&cube, &sphere}) {
    const Mesh m = run_triangulate(*in);
    EXPECT_EQ(kiln::mesh_consistency_error(m), "");
    size_t expected = 0;
    for (size_t f = 0; f < in->face_count(); ++f) expected += in->face_size(f) - 2;
    EXPECT_EQ(m.face_count(), expected);
    for (size_t f = 0; f < m.face_count(); ++f) EXPECT_EQ(m.face_size(f), 3u);
    EXPECT_NEAR(total_area(m), total_area(*in), 1e-5 * total_area(*in));
    EXPECT_EQ(m.positions, in->positions);
  }
}

TEST(Triangulate, CarriesCornerAttributesMaterialAndSelection) {
  Mesh cube = kiln::make_cube({1, 1, 1}, glm::ivec3(2));
  for (size_t f = 0; f < cube.face_count(); ++f) cube.face_material[f] = uint32_t(f);
  cube.face_selected.assign(cube.face_count(), 0);
  cube.face_selected[5] = 1;
  const Mesh m = run_triangulate(cube);
  ASSERT_EQ(m.face_count(), 2 * cube.face_count());
  // Quad f becomes triangles 2f and 2f + 1, whose corners are corners of the quad.
  for (size_t f = 0; f < cube.face_count(); ++f) {
    for (size_t t = 2 * f; t < 2 * f + 2; ++t) {
      EXPECT_EQ(m.face_material[t], f);
      EXPECT_EQ(m.face_selected[t], f == 5 ? 1 : 0);
      for (uint32_t c = m.face_begin[t]; c < m.face_begin[t + 1]; ++c) {
        bool found = false;
        for (uint32_t o = cube.face_begin[f]; o < cube.face_begin[f + 1]; ++o)
          found |= cube.corner_vertex[o] == m.corner_vertex[c] &&
                   cube.corner_uv0[o] == m.corner_uv0[c] &&
                   cube.corner_normal[o] == m.corner_normal[c];
        EXPECT_TRUE(found) << "triangle " << t << " corner " << c;
      }
    }
  }
}

TEST(Triangulate, EarClipsNonConvexPolygons) {
  // An L of area 3 and a five-pointed star, both reflex; a fan from corner 0
  // would put triangles outside them.
  const Mesh ell = polygon({{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}});
  std::vector<glm::vec2> star;
  for (int i = 0; i < 10; ++i) {
    const float a = 3.14159265f * 2.0f * float(i) / 10.0f + 0.3f, r = i % 2 ? 0.4f : 1.0f;
    star.push_back({r * std::cos(a), r * std::sin(a)});
  }
  for (const Mesh& in : {ell, polygon(star)}) {
    const Mesh m = run_triangulate(in);
    EXPECT_EQ(m.face_count(), in.corner_count() - 2);
    expect_front_triangles(m);
    EXPECT_NEAR(total_area(m), total_area(in), 1e-6 * total_area(in));
    for (uint32_t mat : m.face_material) EXPECT_EQ(mat, 4u);
    for (size_t c = 0; c < m.corner_count(); ++c)
      EXPECT_EQ(m.corner_uv0[c], glm::vec2(m.positions[m.corner_vertex[c]]));
  }
  EXPECT_NEAR(total_area(run_triangulate(ell)), 3.0, 1e-9);
}

TEST(Triangulate, TiltedNonConvexFaceUsesItsOwnPlane) {
  // The L rotated out of the XY plane: its projection on XY would be thin.
  Mesh ell = polygon({{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}});
  for (glm::vec3& p : ell.positions) p = {p.x, p.y * 0.1f, p.y};
  const Mesh m = run_triangulate(ell);
  EXPECT_NEAR(total_area(m), total_area(ell), 1e-6 * total_area(ell));
  const glm::dvec3 n = kiln::face_area_vector(ell, 0);
  for (size_t f = 0; f < m.face_count(); ++f)
    EXPECT_GT(glm::dot(kiln::face_area_vector(m, f), n), 0.0);
}

TEST(Triangulate, TrianglesAreLeftAlone) {
  const Mesh tri = polygon({{0, 0}, {1, 0}, {0, 1}});
  const Mesh m = run_triangulate(tri);
  EXPECT_EQ(m.corner_vertex, tri.corner_vertex);
  EXPECT_EQ(m.face_begin, tri.face_begin);
}

}  // namespace
