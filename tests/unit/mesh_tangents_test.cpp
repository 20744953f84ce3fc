// MikkTSpace tangents: defining properties in glTF's frame, and agreement with
// the reference implementation (the `mikktspace` npm package, run through
// node, fed v flipped as glTF producers feed it).
#include <cmath>
#include <numbers>
#include <string>

#include <gtest/gtest.h>

#include "baker/mesh/adjacency.h"
#include "baker/mesh/mesh.h"
#include "baker/mesh/normals.h"
#include "baker/mesh/primitives.h"
#include "baker/mesh/tangents.h"
#include "support/mikktspace_reference.h"
#include "support/op_harness.h"

namespace {

using kiln::Mesh;

// An n x n grid in XY with UVs from `uv_of(i, j)` and +Z normals.
template <class UV>
Mesh grid(int n, UV uv_of) {
  Mesh m;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) m.positions.push_back({float(i), float(j), 0.0f});
  auto at = [&](int i, int j) { return uint32_t(j * (n + 1) + i); };
  const glm::vec3 z(0, 0, 1);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i)
      m.add_face({at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)}, {z, z, z, z},
                 {uv_of(i, j), uv_of(i + 1, j), uv_of(i + 1, j + 1), uv_of(i, j + 1)});
  return m;
}

// Splits every quad into triangles 0 1 2 and 0 2 3 (the reference only takes
// what it is given, so both sides see the same triangles).
Mesh triangulated(const Mesh& in) {
  Mesh m;
  m.positions = in.positions;
  for (size_t f = 0; f < in.face_count(); ++f) {
    const uint32_t b = in.face_begin[f], n = in.face_size(f);
    for (uint32_t i = 1; i + 1 < n; ++i)
      for (uint32_t c : {b, b + i, b + i + 1}) {
        m.corner_vertex.push_back(in.corner_vertex[c]);
        m.corner_normal.push_back(in.corner_normal[c]);
        m.corner_uv0.push_back(in.corner_uv0[c]);
      }
  }
  for (size_t t = 0; t < m.corner_vertex.size() / 3; ++t) {
    m.face_begin.push_back(uint32_t(3 * (t + 1)));
    m.face_material.push_back(0);
  }
  return m;
}

// A sheet twisted a quarter turn about X, with skewed UVs whose right part is
// mirrored (u runs backwards there), and smooth normals.
Mesh twisted_sheet() {
  Mesh m = grid(12, [](int i, int j) {
    const float u = float(i) / 12.0f, v = float(j) / 12.0f;
    return glm::vec2((i <= 6 ? u : 1.0f - u) + 0.3f * v, v - 0.1f * u * u);
  });
  for (glm::vec3& p : m.positions) {
    const float a = p.x / 12.0f * float(std::numbers::pi) / 2.0f;
    const float y = p.y - 6.0f;
    p = glm::vec3(p.x, y * std::cos(a), y * std::sin(a) + 0.05f * p.x * p.x);
  }
  kiln::NormalOptions o;
  o.smoothing_angle_degrees = 180.0f;
  m.corner_normal = kiln::smooth_corner_normals(m, kiln::build_adjacency(m), o);
  return m;
}

// glTF's UV origin is the image's top-left, so an upright mapping of the XY
// grid (the image's top at +Y) has v = 1 - y, and the bitangent
// cross(N, T) * w must point to +Y, where v decreases: the way a normal map's
// +Y (image up) lies on the surface.
TEST(MeshTangents, UprightMappingHasPositiveSignAndBitangentTowardsImageUp) {
  const Mesh m =
      grid(4, [](int i, int j) { return glm::vec2(float(i) * 0.25f, 1.0f - float(j) * 0.25f); });
  for (const glm::vec4& t : kiln::mikktspace_tangents(m)) {
    EXPECT_NEAR(glm::length(glm::vec3(t) - glm::vec3(1, 0, 0)), 0.0f, 1e-6f);
    EXPECT_EQ(t.w, 1.0f);
    EXPECT_GT((glm::cross(glm::vec3(0, 0, 1), glm::vec3(t)) * t.w).y, 0.99f);
  }
}

// The same grid with v growing upwards shows its image upside down: the
// bitangent still points where v decreases, now -Y, so w is -1.
TEST(MeshTangents, UpsideDownMappingHasNegativeSign) {
  const Mesh m =
      grid(4, [](int i, int j) { return glm::vec2(float(i) * 0.25f, float(j) * 0.25f); });
  for (const glm::vec4& t : kiln::mikktspace_tangents(m)) {
    EXPECT_NEAR(glm::length(glm::vec3(t) - glm::vec3(1, 0, 0)), 0.0f, 1e-6f);
    EXPECT_EQ(t.w, -1.0f);
    EXPECT_LT((glm::cross(glm::vec3(0, 0, 1), glm::vec3(t)) * t.w).y, -0.99f);
  }
}

TEST(MeshTangents, MirroredUVsFlipTheSign) {
  const Mesh m = grid(
      4, [](int i, int j) { return glm::vec2(1.0f - float(i) * 0.25f, 1.0f - float(j) * 0.25f); });
  for (const glm::vec4& t : kiln::mikktspace_tangents(m)) {
    EXPECT_NEAR(glm::length(glm::vec3(t) - glm::vec3(-1, 0, 0)), 0.0f, 1e-6f);
    // The bitangent cross(N, T) * w must still point where v decreases, +Y.
    EXPECT_EQ(t.w, -1.0f);
    EXPECT_GT((glm::cross(glm::vec3(0, 0, 1), glm::vec3(t)) * t.w).y, 0.99f);
  }
}

// On any mesh, each corner's bitangent lies on the side of decreasing v of
// its own triangle: dot(cross(N, T) * w, -dP/dv) > 0, dP/dv from the
// triangle's positions and UVs (triangles of no UV area excepted).
TEST(MeshTangents, BitangentPointsTowardsDecreasingVOnEveryTriangle) {
  const Mesh m = triangulated(twisted_sheet());
  const std::vector<glm::vec4> t = kiln::mikktspace_tangents(m);
  size_t checked = 0;
  for (size_t f = 0; f < m.face_count(); ++f) {
    const uint32_t b = m.face_begin[f];
    const glm::dvec3 p0(m.positions[m.corner_vertex[b]]), p1(m.positions[m.corner_vertex[b + 1]]),
        p2(m.positions[m.corner_vertex[b + 2]]);
    const glm::dvec2 t0(m.corner_uv0[b]), t1(m.corner_uv0[b + 1]), t2(m.corner_uv0[b + 2]);
    const glm::dvec3 e1 = p1 - p0, e2 = p2 - p0;
    const glm::dvec2 d1 = t1 - t0, d2 = t2 - t0;
    const double det = d1.x * d2.y - d1.y * d2.x;
    if (std::abs(det) < 1e-12) continue;
    const glm::dvec3 dp_dv = (d1.x * e2 - d2.x * e1) / det;
    for (uint32_t c = b; c < b + 3; ++c) {
      const glm::dvec3 bitangent =
          glm::cross(glm::dvec3(m.corner_normal[c]), glm::dvec3(glm::vec3(t[c]))) * double(t[c].w);
      EXPECT_GT(glm::dot(bitangent, -dp_dv), 0.0) << "corner " << c;
      ++checked;
    }
  }
  EXPECT_EQ(checked, m.corner_count());
}

TEST(MeshTangents, UnitAndOrthogonalToTheNormal) {
  const Mesh m = twisted_sheet();
  const std::vector<glm::vec4> t = kiln::mikktspace_tangents(m);
  ASSERT_EQ(t.size(), m.corner_count());
  for (size_t c = 0; c < t.size(); ++c) {
    EXPECT_NEAR(glm::length(glm::vec3(t[c])), 1.0f, 1e-5f) << c;
    EXPECT_NEAR(glm::dot(glm::vec3(t[c]), m.corner_normal[c]), 0.0f, 1e-5f) << c;
    EXPECT_TRUE(t[c].w == 1.0f || t[c].w == -1.0f);
  }
}

TEST(MeshTangents, RequiresNormalsAndUVs) {
  Mesh m = grid(1, [](int i, int j) { return glm::vec2(float(i), float(j)); });
  m.corner_uv0.clear();
  EXPECT_THROW(kiln::mikktspace_tangents(m), std::invalid_argument);
}

// Compares with the reference at every corner of every triangle that has UV
// area; returns how many corners were compared. On a triangle without UV
// area the tangent means nothing, and the two differ by design there: kiln
// gives a corner no group reached the tangent of another corner on its
// vertex, the reference leaves it at (1, 0, 0), w = -1.
size_t expect_matches_reference(const Mesh& m, const std::string& name) {
  const std::vector<glm::vec4> mine = kiln::mikktspace_tangents(m);
  const std::vector<glm::vec4> ref = kiln::test::reference_tangents(m, name);
  EXPECT_EQ(ref.size(), mine.size());
  if (ref.size() != mine.size()) return 0;
  double worst = 0.0;
  size_t compared = 0;
  for (size_t f = 0; f < m.face_count(); ++f) {
    const uint32_t b = m.face_begin[f];
    const glm::dvec2 t0(m.corner_uv0[b]), e1 = glm::dvec2(m.corner_uv0[b + 1]) - t0,
                                          e2 = glm::dvec2(m.corner_uv0[b + 2]) - t0;
    if (!(std::abs(e1.x * e2.y - e1.y * e2.x) > 1e-12)) continue;
    for (uint32_t c = b; c < b + 3; ++c) {
      const double cosine =
          glm::dot(glm::normalize(glm::dvec3(mine[c])), glm::normalize(glm::dvec3(ref[c])));
      const double degrees = std::acos(std::clamp(cosine, -1.0, 1.0)) * 180.0 / std::numbers::pi;
      worst = std::max(worst, degrees);
      EXPECT_LT(degrees, 0.1) << name << " corner " << c;
      EXPECT_EQ(mine[c].w, ref[c].w) << name << " corner " << c;
      ++compared;
    }
  }
  ::testing::Test::RecordProperty(name + "_worst_degrees", std::to_string(worst));
  return compared;
}

TEST(MeshTangents, MatchesReferenceOnATriangulatedSphere) {
  const Mesh m = triangulated(kiln::make_sphere(1.0f, 24, 12));
  EXPECT_EQ(expect_matches_reference(m, "sphere"), m.corner_count());
}

TEST(MeshTangents, MatchesReferenceOnATwistedMirroredSheet) {
  const Mesh m = triangulated(twisted_sheet());
  EXPECT_EQ(expect_matches_reference(m, "twisted"), m.corner_count());
}

// A mesh built the way the sample projects build one: a cylinder hollowed by
// an extrude (faces of no UV area on the inset walls), creased, subdivided
// and twisted. Triangles without UV derivatives must not start groups of
// their own, or they hand their neighbours a made-up frame.
kiln::Mesh hollow_vase() {
  using kiln::test::run_op;
  auto mesh_of = [](const kiln::Value& v) { return std::get<std::shared_ptr<Mesh>>(v); };
  auto step = [&](const char* op, const nlohmann::json& params, const kiln::Value& in) {
    kiln::test::TestInputs inputs;
    inputs.add("in", in);
    return run_op(op, params, inputs);
  };
  kiln::test::TestInputs none;
  kiln::Value v = run_op("mesh.cylinder",
                         {{"radius", 0.22}, {"height", 0.8}, {"facets", 12}, {"slices", 4}}, none);
  v = step("mesh.select", {{"mode", "normal"}, {"direction", {0, 1, 0}}, {"angle", 10}}, v);
  v = step("mesh.extrude", {{"inset", 0.2}, {"distance", -0.65}}, v);
  v = step("mesh.crease", {{"weight", 2}}, v);
  v = step("mesh.subdivide", {{"levels", 2}}, v);
  v = step("mesh.twist", {{"degrees_per_unit", 45}}, v);
  return *mesh_of(v);
}

TEST(MeshTangents, MatchesReferenceOnAHollowedSubdividedVase) {
  const Mesh m = triangulated(hollow_vase());
  // The extrude's inset walls are a band of no UV area.
  EXPECT_GT(expect_matches_reference(m, "vase"), m.corner_count() * 3 / 4);
}

}  // namespace
