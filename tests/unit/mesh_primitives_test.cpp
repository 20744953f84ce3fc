#include <cmath>
#include <map>
#include <memory>
#include <set>
#include <utility>
#include <variant>

#include <gtest/gtest.h>

#include "baker/mesh/face_geometry.h"
#include "baker/mesh/primitives.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "support/op_harness.h"

namespace {

using kiln::face_area_vector;
using kiln::face_centroid;
using kiln::Mesh;

// Runs primitive op `name` (no inputs) with its defaults updated by `overrides`.
std::shared_ptr<Mesh> run_mesh_op(const char* name, const nlohmann::json& overrides) {
  kiln::test::TestInputs none;
  return std::get<std::shared_ptr<Mesh>>(kiln::test::run_op(name, overrides, none, "prim"));
}

// Counts each directed edge (corner to next corner) over all faces.
std::map<std::pair<uint32_t, uint32_t>, int> directed_edges(const Mesh& m) {
  std::map<std::pair<uint32_t, uint32_t>, int> edges;
  for (size_t f = 0; f < m.face_count(); ++f) {
    const uint32_t b = m.face_begin[f], n = m.face_size(f);
    for (uint32_t i = 0; i < n; ++i)
      ++edges[{m.corner_vertex[b + i], m.corner_vertex[b + (i + 1) % n]}];
  }
  return edges;
}

// Closed and consistently oriented: every edge is used by exactly two faces,
// once in each direction. Returns the number of undirected edges.
size_t expect_closed_oriented(const Mesh& m) {
  const auto edges = directed_edges(m);
  for (const auto& [e, count] : edges) {
    EXPECT_EQ(count, 1) << e.first << "->" << e.second;
    auto twin = edges.find({e.second, e.first});
    EXPECT_TRUE(twin != edges.end()) << "open edge " << e.first << "->" << e.second;
  }
  return edges.size() / 2;
}

// For convex shapes around the origin: each face runs CCW seen from outside and
// every corner normal is unit length and points outwards.
void expect_front_faces_outward(const Mesh& m) {
  for (size_t f = 0; f < m.face_count(); ++f) {
    const glm::dvec3 c = face_centroid(m, f);
    const glm::dvec3 area = face_area_vector(m, f);
    EXPECT_GT(glm::length(area), 0.0) << "face " << f;
    EXPECT_GT(glm::dot(area, c), 0.0) << "face " << f << " is wound clockwise";
    for (uint32_t i = m.face_begin[f]; i < m.face_begin[f + 1]; ++i) {
      const glm::vec3 n = m.corner_normal[i];
      EXPECT_NEAR(glm::length(n), 1.0f, 1e-5f) << "corner " << i;
      EXPECT_GT(glm::dot(glm::dvec3(n), c), 0.0) << "corner " << i;
    }
  }
}

void expect_uvs_in_unit_square(const Mesh& m) {
  ASSERT_EQ(m.corner_uv0.size(), m.corner_count());
  for (const glm::vec2& uv : m.corner_uv0) {
    EXPECT_GE(uv.x, 0.0f);
    EXPECT_LE(uv.x, 1.0f);
    EXPECT_GE(uv.y, 0.0f);
    EXPECT_LE(uv.y, 1.0f);
  }
}

TEST(MeshOps, EveryParamHasDefaultRangeAndDoc) {
  for (const char* name : {"mesh.cube", "mesh.sphere"}) {
    const kiln::OpSpec* spec = kiln::Registry::global().find(name);
    ASSERT_NE(spec, nullptr) << name;
    EXPECT_EQ(spec->version, 1);
    EXPECT_EQ(spec->output, kiln::ValueType::mesh);
    for (const kiln::ParamSpec& p : spec->params) {
      EXPECT_FALSE(p.default_value.is_null()) << name << "." << p.name;
      EXPECT_FALSE(p.doc.empty()) << name << "." << p.name;
      EXPECT_TRUE(p.min && p.max) << name << "." << p.name;
    }
  }
}

TEST(Cube, OneSegmentIsEightWeldedVertices) {
  const Mesh m = kiln::make_cube({1, 1, 1}, 1);
  EXPECT_EQ(kiln::mesh_consistency_error(m), "");
  EXPECT_EQ(m.vertex_count(), 8u);
  EXPECT_EQ(m.face_count(), 6u);
  EXPECT_EQ(m.corner_count(), 24u);
  for (size_t f = 0; f < 6; ++f) EXPECT_EQ(m.face_size(f), 4u);
  const size_t edges = expect_closed_oriented(m);
  EXPECT_EQ(edges, 12u);
  std::set<std::tuple<float, float, float>> distinct;
  for (const glm::vec3& p : m.positions) {
    for (int k = 0; k < 3; ++k) EXPECT_EQ(std::abs(p[k]), 0.5f);
    distinct.insert({p.x, p.y, p.z});
  }
  EXPECT_EQ(distinct.size(), 8u);
}

TEST(Cube, FlatNormalsMatchTheFaces) {
  const Mesh m = kiln::make_cube({2, 3, 4}, 2);
  expect_front_faces_outward(m);
  std::set<std::tuple<float, float, float>> directions;
  for (size_t f = 0; f < m.face_count(); ++f) {
    const glm::dvec3 area = glm::normalize(face_area_vector(m, f));
    for (uint32_t i = m.face_begin[f]; i < m.face_begin[f + 1]; ++i) {
      EXPECT_NEAR(glm::length(glm::dvec3(m.corner_normal[i]) - area), 0.0, 1e-6);
      directions.insert({m.corner_normal[i].x, m.corner_normal[i].y, m.corner_normal[i].z});
    }
  }
  EXPECT_EQ(directions.size(), 6u);
}

TEST(Cube, SegmentsTessellateAClosedSurface) {
  for (int s : {2, 3, 7}) {
    const Mesh m = kiln::make_cube({1, 2, 0.5f}, s);
    EXPECT_EQ(kiln::mesh_consistency_error(m), "");
    const size_t n = size_t(s);
    EXPECT_EQ(m.vertex_count(), (n + 1) * (n + 1) * (n + 1) - (n - 1) * (n - 1) * (n - 1));
    EXPECT_EQ(m.face_count(), 6 * n * n);
    const size_t edges = expect_closed_oriented(m);
    EXPECT_EQ(int64_t(m.vertex_count()) - int64_t(edges) + int64_t(m.face_count()), 2);
  }
}

TEST(Cube, SizeSetsTheBounds) {
  const Mesh m = kiln::make_cube({2, 3, 4}, 3);
  glm::vec3 lo(1e9f), hi(-1e9f);
  for (const glm::vec3& p : m.positions) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  EXPECT_EQ(lo, glm::vec3(-1.0f, -1.5f, -2.0f));
  EXPECT_EQ(hi, glm::vec3(1.0f, 1.5f, 2.0f));
}

TEST(Cube, EachSideSpansTheUnitSquare) {
  const Mesh m = kiln::make_cube({1, 1, 1}, 1);
  expect_uvs_in_unit_square(m);
  for (size_t f = 0; f < m.face_count(); ++f) {
    std::set<std::pair<float, float>> uvs;
    for (uint32_t i = m.face_begin[f]; i < m.face_begin[f + 1]; ++i)
      uvs.insert({m.corner_uv0[i].x, m.corner_uv0[i].y});
    EXPECT_EQ(uvs, (std::set<std::pair<float, float>>{{0, 0}, {0, 1}, {1, 0}, {1, 1}}));
  }
}

TEST(Cube, SideFacesAreUpright) {
  // glTF's v runs down the image: on a side face, higher y means smaller v.
  const Mesh m = kiln::make_cube({1, 1, 1}, 2);
  for (size_t f = 0; f < m.face_count(); ++f) {
    if (m.corner_normal[m.face_begin[f]].y != 0.0f) continue;
    for (uint32_t i = m.face_begin[f]; i < m.face_begin[f + 1]; ++i)
      EXPECT_FLOAT_EQ(m.corner_uv0[i].y, 0.5f - m.positions[m.corner_vertex[i]].y);
  }
}

TEST(Sphere, PolesAreSingleVerticesWithTriangleFans) {
  const int segments = 12, rings = 7;
  const Mesh m = kiln::make_sphere(2.0f, segments, rings);
  EXPECT_EQ(kiln::mesh_consistency_error(m), "");
  EXPECT_EQ(m.vertex_count(), 2u + size_t(rings - 1) * segments);
  EXPECT_EQ(m.face_count(), size_t(segments) * rings);
  int at_north = 0, at_south = 0, triangles = 0;
  for (const glm::vec3& p : m.positions) {
    at_north += p == glm::vec3(0, 2, 0);
    at_south += p == glm::vec3(0, -2, 0);
  }
  EXPECT_EQ(at_north, 1);
  EXPECT_EQ(at_south, 1);
  for (size_t f = 0; f < m.face_count(); ++f) {
    ASSERT_TRUE(m.face_size(f) == 3 || m.face_size(f) == 4);
    if (m.face_size(f) == 3) {
      ++triangles;
      bool touches_pole = false;
      for (uint32_t i = m.face_begin[f]; i < m.face_begin[f + 1]; ++i)
        touches_pole |= std::abs(std::abs(m.positions[m.corner_vertex[i]].y) - 2.0f) < 1e-6f;
      EXPECT_TRUE(touches_pole) << "face " << f;
    }
  }
  EXPECT_EQ(triangles, 2 * segments);
}

TEST(Sphere, ClosedWithEulerCharacteristicTwo) {
  for (auto [segments, rings] : {std::pair{3, 2}, {4, 3}, {32, 16}, {17, 9}}) {
    const Mesh m = kiln::make_sphere(0.5f, segments, rings);
    EXPECT_EQ(kiln::mesh_consistency_error(m), "");
    const size_t edges = expect_closed_oriented(m);
    EXPECT_EQ(int64_t(m.vertex_count()) - int64_t(edges) + int64_t(m.face_count()), 2)
        << segments << "x" << rings;
  }
}

TEST(Sphere, SmoothOutwardNormalsAndCounterClockwiseFaces) {
  const Mesh m = kiln::make_sphere(1.5f, 24, 12);
  expect_front_faces_outward(m);
  for (size_t c = 0; c < m.corner_count(); ++c) {
    const glm::vec3 p = m.positions[m.corner_vertex[c]];
    EXPECT_NEAR(glm::length(p), 1.5f, 1e-5f);
    EXPECT_NEAR(glm::length(m.corner_normal[c] - p / 1.5f), 0.0f, 1e-5f);
  }
}

TEST(Sphere, SeamSharesVerticesButNotUVs) {
  const int segments = 8;
  const Mesh m = kiln::make_sphere(1.0f, segments, 4);
  expect_uvs_in_unit_square(m);
  // Corners with u = 1 sit on the same vertices as corners with u = 0.
  std::set<uint32_t> at_u0, at_u1;
  for (size_t c = 0; c < m.corner_count(); ++c) {
    if (m.corner_uv0[c].x == 0.0f) at_u0.insert(m.corner_vertex[c]);
    if (m.corner_uv0[c].x == 1.0f) at_u1.insert(m.corner_vertex[c]);
  }
  EXPECT_EQ(at_u1.size(), 3u);  // one per inner ring
  EXPECT_EQ(at_u0, at_u1);
  // Within a face, u never jumps across the seam.
  for (size_t f = 0; f < m.face_count(); ++f)
    for (uint32_t i = m.face_begin[f]; i < m.face_begin[f + 1]; ++i)
      for (uint32_t j = m.face_begin[f]; j < m.face_begin[f + 1]; ++j)
        EXPECT_LE(std::abs(m.corner_uv0[i].x - m.corner_uv0[j].x), 1.0f / segments + 1e-6f);
}

TEST(Sphere, VRunsFromTheNorthPole) {
  const Mesh m = kiln::make_sphere(1.0f, 6, 5);
  for (size_t c = 0; c < m.corner_count(); ++c) {
    const float y = m.positions[m.corner_vertex[c]].y;
    EXPECT_NEAR(std::cos(m.corner_uv0[c].y * 3.14159265f), y, 1e-5f);
  }
}

TEST(PrimitiveOps, CubeThroughTheRegistry) {
  auto m = run_mesh_op("mesh.cube", {{"size", {2, 2, 2}}, {"segments", 2}});
  ASSERT_TRUE(m);
  EXPECT_EQ(m->vertex_count(), 26u);
  EXPECT_EQ(m->face_count(), 24u);
  expect_closed_oriented(*m);
  expect_front_faces_outward(*m);
}

TEST(PrimitiveOps, SphereDefaults) {
  auto m = run_mesh_op("mesh.sphere", nlohmann::json::object());
  ASSERT_TRUE(m);
  EXPECT_EQ(m->vertex_count(), 2u + 15u * 32u);
  EXPECT_EQ(m->face_count(), 32u * 16u);
  EXPECT_NEAR(glm::length(m->positions[0]), 0.5f, 1e-6f);
}

}  // namespace
