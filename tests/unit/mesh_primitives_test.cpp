#include <cmath>
#include <map>
#include <memory>
#include <set>
#include <utility>
#include <variant>

#include <gtest/gtest.h>

#include "baker/mesh/face_geometry.h"
#include "baker/mesh/primitives.h"
#include "baker/mesh/validate.h"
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
  for (const char* name : {"mesh.grid", "mesh.cube", "mesh.sphere", "mesh.icosphere",
                           "mesh.cylinder", "mesh.cone", "mesh.torus", "mesh.disc"}) {
    const kiln::OpSpec* spec = kiln::Registry::global().find(name);
    ASSERT_NE(spec, nullptr) << name;
    EXPECT_EQ(spec->version, 1);
    EXPECT_EQ(spec->output, kiln::ValueType::mesh);
    for (const kiln::ParamSpec& p : spec->params) {
      EXPECT_FALSE(p.default_value.is_null()) << name << "." << p.name;
      EXPECT_FALSE(p.doc.empty()) << name << "." << p.name;
      if (p.type != kiln::ParamType::Bool) {
        EXPECT_TRUE(p.min && p.max) << name << "." << p.name;
      }
    }
  }
}

TEST(Cube, OneSegmentIsEightWeldedVertices) {
  const Mesh m = kiln::make_cube({1, 1, 1}, glm::ivec3(1));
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
  const Mesh m = kiln::make_cube({2, 3, 4}, glm::ivec3(2));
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
    const Mesh m = kiln::make_cube({1, 2, 0.5f}, glm::ivec3(s));
    EXPECT_EQ(kiln::mesh_consistency_error(m), "");
    const size_t n = size_t(s);
    EXPECT_EQ(m.vertex_count(), (n + 1) * (n + 1) * (n + 1) - (n - 1) * (n - 1) * (n - 1));
    EXPECT_EQ(m.face_count(), 6 * n * n);
    const size_t edges = expect_closed_oriented(m);
    EXPECT_EQ(int64_t(m.vertex_count()) - int64_t(edges) + int64_t(m.face_count()), 2);
  }
}

TEST(Cube, SizeSetsTheBounds) {
  const Mesh m = kiln::make_cube({2, 3, 4}, glm::ivec3(3));
  glm::vec3 lo(1e9f), hi(-1e9f);
  for (const glm::vec3& p : m.positions) {
    lo = glm::min(lo, p);
    hi = glm::max(hi, p);
  }
  EXPECT_EQ(lo, glm::vec3(-1.0f, -1.5f, -2.0f));
  EXPECT_EQ(hi, glm::vec3(1.0f, 1.5f, 2.0f));
}

TEST(Cube, EachSideSpansTheUnitSquare) {
  const Mesh m = kiln::make_cube({1, 1, 1}, glm::ivec3(1));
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
  const Mesh m = kiln::make_cube({1, 1, 1}, glm::ivec3(2));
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

// validate_mesh agrees: consistent, manifold with the given closedness, no
// degenerate faces, every vertex used, and the expected Euler characteristic.
void expect_valid(const Mesh& m, bool closed, long euler) {
  ASSERT_EQ(kiln::mesh_consistency_error(m), "");
  const kiln::MeshValidation v = kiln::validate_mesh(m);
  EXPECT_EQ(v.closed_manifold(), closed) << v.summary();
  EXPECT_EQ(v.nonmanifold_edges, 0u) << v.summary();
  EXPECT_EQ(v.nonmanifold_vertices, 0u) << v.summary();
  EXPECT_EQ(v.degenerate_faces, 0u) << v.summary();
  EXPECT_EQ(v.unused_vertices, 0u) << v.summary();
  EXPECT_EQ(v.euler_characteristic(), euler) << v.summary();
  if (closed) expect_closed_oriented(m);
  ASSERT_EQ(m.corner_normal.size(), m.corner_count());
  for (const glm::vec3& n : m.corner_normal) EXPECT_NEAR(glm::length(n), 1.0f, 1e-5f);
}

// For a convex solid around `inside`: every face runs counter-clockwise seen
// from outside and every corner normal points away from `inside`.
void expect_outward_from(const Mesh& m, glm::dvec3 inside) {
  for (size_t f = 0; f < m.face_count(); ++f) {
    const glm::dvec3 c = face_centroid(m, f) - inside;
    EXPECT_GT(glm::dot(face_area_vector(m, f), c), 0.0) << "face " << f << " faces inwards";
    for (uint32_t i = m.face_begin[f]; i < m.face_begin[f + 1]; ++i)
      EXPECT_GT(glm::dot(glm::dvec3(m.corner_normal[i]), c), 0.0) << "corner " << i;
  }
}

// Every face and corner normal of a flat shape faces +Y.
void expect_facing_up(const Mesh& m) {
  for (size_t f = 0; f < m.face_count(); ++f) {
    const glm::dvec3 a = face_area_vector(m, f);
    EXPECT_GT(a.y, 0.0) << "face " << f;
    EXPECT_NEAR(a.x, 0.0, 1e-9);
    EXPECT_NEAR(a.z, 0.0, 1e-9);
  }
  for (const glm::vec3& n : m.corner_normal) EXPECT_EQ(n, glm::vec3(0, 1, 0));
}

glm::dvec3 mean_position(const Mesh& m) {
  glm::dvec3 sum(0.0);
  for (const glm::vec3& p : m.positions) sum += glm::dvec3(p);
  return sum / double(m.vertex_count());
}

// The op's OpError for `overrides`, naming `param`, with `text` in its message.
void expect_op_error(const char* op, const nlohmann::json& overrides, const char* param,
                     const char* text) {
  try {
    run_mesh_op(op, overrides);
    ADD_FAILURE() << op << " " << overrides.dump() << " did not throw";
  } catch (const kiln::OpError& e) {
    EXPECT_EQ(e.param(), param) << e.what();
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

TEST(Grid, OpenPlaneFacingUpWithExpectedCounts) {
  const Mesh m = kiln::make_grid({2.0f, 4.0f}, {3, 5});
  expect_valid(m, false, 1);
  EXPECT_EQ(m.vertex_count(), 4u * 6u);
  EXPECT_EQ(m.face_count(), 15u);
  EXPECT_EQ(kiln::validate_mesh(m).boundary_edges, 2u * (3u + 5u));
  expect_facing_up(m);
  expect_uvs_in_unit_square(m);
  for (const glm::vec3& p : m.positions) {
    EXPECT_EQ(p.y, 0.0f);
    EXPECT_LE(std::abs(p.x), 1.0f);
    EXPECT_LE(std::abs(p.z), 2.0f);
  }
  // u follows X, v follows Z, each over [0, 1].
  for (size_t c = 0; c < m.corner_count(); ++c) {
    const glm::vec3 p = m.positions[m.corner_vertex[c]];
    EXPECT_FLOAT_EQ(m.corner_uv0[c].x, p.x / 2.0f + 0.5f);
    EXPECT_FLOAT_EQ(m.corner_uv0[c].y, p.z / 4.0f + 0.5f);
  }
}

TEST(Cube, SegmentsPerAxisMakeAClosedBox) {
  const Mesh m = kiln::make_cube({1, 2, 3}, {2, 3, 4});
  expect_valid(m, true, 2);
  EXPECT_EQ(m.face_count(), 2u * (2 * 3 + 3 * 4 + 4 * 2));
  EXPECT_EQ(m.vertex_count(), 3u * 4u * 5u - 1u * 2u * 3u);
  expect_front_faces_outward(m);
  expect_uvs_in_unit_square(m);
}

TEST(Cube, OneNumberSegmentsStillMeansAllAxes) {
  auto one = run_mesh_op("mesh.cube", {{"segments", 3}});
  auto three = run_mesh_op("mesh.cube", {{"segments", {3, 3, 3}}});
  EXPECT_EQ(one->positions, three->positions);
  EXPECT_EQ(one->corner_vertex, three->corner_vertex);
  auto per_axis = run_mesh_op("mesh.cube", {{"segments", {1, 2, 3}}});
  EXPECT_EQ(per_axis->face_count(), 2u * (1 * 2 + 2 * 3 + 3 * 1));
}

TEST(Icosphere, SubdivisionLevelsAreClosedSpheres) {
  for (int level : {0, 1, 3}) {
    const Mesh m = kiln::make_icosphere(2.0f, level);
    const size_t k = size_t(1) << (2 * level);
    EXPECT_EQ(m.vertex_count(), 10 * k + 2) << level;
    EXPECT_EQ(m.face_count(), 20 * k) << level;
    expect_valid(m, true, 2);
    expect_front_faces_outward(m);
    for (const glm::vec3& p : m.positions) EXPECT_NEAR(glm::length(p), 2.0f, 1e-5f);
    for (size_t c = 0; c < m.corner_count(); ++c)
      EXPECT_NEAR(glm::length(m.corner_normal[c] - m.positions[m.corner_vertex[c]] / 2.0f), 0.0f,
                  1e-5f);
    expect_uvs_in_unit_square(m);
  }
}

TEST(Icosphere, PolesAreVerticesAndNetUVsKeepTriangleShapes) {
  const Mesh m = kiln::make_icosphere(1.0f, 0);
  EXPECT_EQ(m.positions[0], glm::vec3(0, 1, 0));
  // Every net triangle is equilateral with side 1/5.5 of the texture width.
  for (size_t f = 0; f < m.face_count(); ++f) {
    const uint32_t b = m.face_begin[f];
    for (int i = 0; i < 3; ++i)
      EXPECT_NEAR(glm::length(m.corner_uv0[b + i] - m.corner_uv0[b + (i + 1) % 3]), 1.0 / 5.5,
                  1e-6);
  }
}

TEST(Cylinder, CappedIsClosedWithOneCentreVertexPerCap) {
  const int f = 12, s = 3, r = 2;
  const Mesh m = kiln::make_cylinder(0.5f, 0.5f, 2.0f, f, s, r, true, 360.0f);
  expect_valid(m, true, 2);
  EXPECT_EQ(m.vertex_count(), size_t((s + 1) * f + 2 * ((r - 1) * f + 1)));
  EXPECT_EQ(m.face_count(), size_t(f * s + 2 * f * r));
  expect_front_faces_outward(m);
  expect_uvs_in_unit_square(m);
  int centres = 0;
  for (const glm::vec3& p : m.positions) centres += p.x == 0.0f && p.z == 0.0f;
  EXPECT_EQ(centres, 2);
}

TEST(Cylinder, UncappedIsAnOpenTube) {
  const Mesh m = kiln::make_cylinder(1.0f, 1.0f, 1.0f, 16, 2, 1, false, 360.0f);
  expect_valid(m, false, 0);
  EXPECT_EQ(m.vertex_count(), 16u * 3u);
  EXPECT_EQ(kiln::validate_mesh(m).boundary_edges, 32u);
  // Side normals are horizontal and radial.
  for (size_t c = 0; c < m.corner_count(); ++c) {
    const glm::vec3 p = m.positions[m.corner_vertex[c]];
    EXPECT_NEAR(glm::length(m.corner_normal[c] - glm::vec3(p.x, 0, p.z)), 0.0f, 1e-5f);
  }
}

TEST(Cylinder, PartialArcWithCapsIsAClosedWedge) {
  for (float arc : {90.0f, 180.0f, 270.0f}) {
    const int f = 6, s = 2, r = 3;
    const Mesh m = kiln::make_cylinder(1.0f, 1.0f, 1.0f, f, s, r, true, arc);
    expect_valid(m, true, 2);
    EXPECT_EQ(m.face_count(), size_t(f * s + 2 * f * r + 2 * s * r)) << arc;
    expect_uvs_in_unit_square(m);
    if (arc <= 180.0f) expect_outward_from(m, mean_position(m));
  }
}

TEST(Cylinder, PartialArcWithoutCapsIsAnOpenSheet) {
  const Mesh m = kiln::make_cylinder(1.0f, 1.0f, 1.0f, 1, 1, 1, false, 45.0f);
  expect_valid(m, false, 1);
  EXPECT_EQ(m.vertex_count(), 4u);
}

TEST(Cone, ApexIsOneVertexAndTheConeIsClosed) {
  const int f = 10, s = 3, r = 2;
  const Mesh m = kiln::make_cylinder(0.5f, 0.0f, 1.0f, f, s, r, true, 360.0f);
  expect_valid(m, true, 2);
  EXPECT_EQ(m.vertex_count(), size_t(s * f + 1 + (r - 1) * f + 1));
  EXPECT_EQ(m.face_count(), size_t(f * s + f * r));
  int apex = 0;
  for (const glm::vec3& p : m.positions) apex += p == glm::vec3(0, 0.5f, 0);
  EXPECT_EQ(apex, 1);
  expect_front_faces_outward(m);
  expect_uvs_in_unit_square(m);
  // The side normals lean up by the slope (radius 0.5 over height 1).
  for (size_t c = 0; c < m.corner_count(); ++c)
    if (m.corner_normal[c].y > 0.0f && m.corner_normal[c].y < 0.99f) {
      EXPECT_NEAR(m.corner_normal[c].y, 0.5f / std::sqrt(1.25f), 1e-5f);
    }
}

TEST(Cone, FrustumAndWedgeThroughTheOp) {
  auto frustum = run_mesh_op("mesh.cone", {{"top_radius", 0.25}, {"facets", 8}});
  expect_valid(*frustum, true, 2);
  EXPECT_EQ(frustum->face_count(), 8u * 3u);
  auto wedge = run_mesh_op("mesh.cone", {{"arc", 120}, {"facets", 4}, {"slices", 2}});
  expect_valid(*wedge, true, 2);
  expect_outward_from(*wedge, mean_position(*wedge));
}

TEST(Torus, ClosedGenusOneWithOutwardNormals) {
  const float major = 1.0f, minor = 0.25f;
  const Mesh m = kiln::make_torus(major, minor, 8, 12, 30.0f, 360.0f);
  expect_valid(m, true, 0);
  EXPECT_EQ(m.vertex_count(), 96u);
  EXPECT_EQ(m.face_count(), 96u);
  expect_uvs_in_unit_square(m);
  for (size_t f = 0; f < m.face_count(); ++f) {
    const glm::dvec3 c = face_centroid(m, f);
    const glm::dvec3 ring = glm::normalize(glm::dvec3(c.x, 0.0, c.z)) * double(major);
    EXPECT_GT(glm::dot(face_area_vector(m, f), c - ring), 0.0) << "face " << f;
    for (uint32_t i = m.face_begin[f]; i < m.face_begin[f + 1]; ++i)
      EXPECT_GT(glm::dot(glm::dvec3(m.corner_normal[i]), c - ring), 0.0);
  }
  for (const glm::vec3& p : m.positions) {
    const glm::vec3 ring = glm::normalize(glm::vec3(p.x, 0, p.z)) * major;
    EXPECT_NEAR(glm::length(p - ring), minor, 1e-5f);
  }
}

TEST(Torus, PhaseTurnsTheTubeVertices) {
  const Mesh a = kiln::make_torus(1.0f, 0.25f, 4, 4, 0.0f, 360.0f);
  const Mesh b = kiln::make_torus(1.0f, 0.25f, 4, 4, 90.0f, 360.0f);
  EXPECT_NEAR(a.positions[0].y, 0.0f, 1e-6f);
  EXPECT_NEAR(b.positions[0].y, 0.25f, 1e-6f);
}

TEST(Torus, PartialArcIsAnOpenTube) {
  const Mesh m = kiln::make_torus(1.0f, 0.25f, 8, 5, 0.0f, 180.0f);
  expect_valid(m, false, 0);
  EXPECT_EQ(m.vertex_count(), 8u * 6u);
  EXPECT_EQ(kiln::validate_mesh(m).boundary_edges, 16u);
}

TEST(Disc, FanAroundOneCentreVertex) {
  const Mesh m = kiln::make_disc(1.0f, 0.0f, 12, 3);
  expect_valid(m, false, 1);
  EXPECT_EQ(m.vertex_count(), 12u * 3u + 1u);
  EXPECT_EQ(m.face_count(), 36u);
  expect_facing_up(m);
  expect_uvs_in_unit_square(m);
}

TEST(Disc, InnerRadiusMakesAnAnnulus) {
  const Mesh m = kiln::make_disc(1.0f, 0.5f, 12, 2);
  expect_valid(m, false, 0);
  EXPECT_EQ(m.vertex_count(), 12u * 3u);
  EXPECT_EQ(kiln::validate_mesh(m).boundary_edges, 24u);
  expect_facing_up(m);
  for (const glm::vec3& p : m.positions) EXPECT_GE(glm::length(p), 0.5f - 1e-6f);
}

TEST(PrimitiveOps, DefaultsAreValid) {
  for (auto [name, closed, euler] : {std::tuple{"mesh.grid", false, 1L},
                                     {"mesh.cube", true, 2L},
                                     {"mesh.sphere", true, 2L},
                                     {"mesh.icosphere", true, 2L},
                                     {"mesh.cylinder", true, 2L},
                                     {"mesh.cone", true, 2L},
                                     {"mesh.torus", true, 0L},
                                     {"mesh.disc", false, 1L}}) {
    SCOPED_TRACE(name);
    auto m = run_mesh_op(name, nlohmann::json::object());
    expect_valid(*m, closed, euler);
    expect_uvs_in_unit_square(*m);
  }
}

TEST(PrimitiveOps, FaceCapNamesTheParameter) {
  expect_op_error("mesh.grid", {{"segments", {4096, 4096}}}, "segments", "limit of 4000000");
  expect_op_error("mesh.cube", {{"segments", 1024}}, "segments", "limit of 4000000");
  expect_op_error("mesh.cylinder", {{"facets", 4096}, {"slices", 2048}}, "facets", "lower facets");
  expect_op_error("mesh.cone", {{"slices", 4096}, {"facets", 1024}}, "slices", "lower slices");
  expect_op_error("mesh.torus", {{"facets", 3000}, {"slices", 4000}}, "slices", "faces");
  expect_op_error("mesh.disc", {{"facets", 4096}, {"rings", 4000}}, "facets", "faces");
  EXPECT_THROW(run_mesh_op("mesh.icosphere", {{"level", 9}}), std::invalid_argument);
  EXPECT_THROW(kiln::make_icosphere(1.0f, 9), std::length_error);
  EXPECT_THROW(kiln::make_grid({1, 1}, {4096, 4096}), std::length_error);
}

TEST(PrimitiveOps, BadShapesAreErrorsNamingTheParameter) {
  expect_op_error("mesh.cube", {{"segments", {1, 2.5, 1}}}, "segments", "whole");
  expect_op_error("mesh.grid", {{"segments", 1.5}}, "segments", "whole");
  expect_op_error("mesh.cylinder", {{"facets", 2}}, "facets", "at least 3");
  expect_op_error("mesh.torus", {{"slices", 2}}, "slices", "at least 3");
  expect_op_error("mesh.disc", {{"inner_radius", 0.5}}, "inner_radius", "less than radius");
}

}  // namespace
