// The `shadow` GeoBuffer program: doubled positions, face planes, edge
// records and their directions, caps, closedness errors, index width,
// determinism.
#include <gtest/gtest.h>

#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>


#include "baker/mesh/primitives.h"
#include "packer/program_shadow.h"
#include "support/geobuffer_reading.h"
#include "support/threads.h"

namespace kiln {
namespace {

using test::index_at;

glm::vec4 position(const GeoBuffer& g, uint32_t i) {
  glm::vec4 v;
  std::memcpy(&v[0], g.vertices.data() + size_t(i) * g.layout.stride, 16);
  return v;
}

const GeoStream& stream(const GeoBuffer& g, const char* name) {
  for (const GeoStream& s : g.streams)
    if (s.name == name) return s;
  ADD_FAILURE() << "no stream " << name;
  static const GeoStream none;
  return none;
}

glm::vec4 plane(const GeoBuffer& g, uint32_t f) {
  glm::vec4 p;
  std::memcpy(&p[0], stream(g, "planes").bytes.data() + 16 * size_t(f), 16);
  return p;
}

glm::uvec4 edge(const GeoBuffer& g, uint32_t e) {
  glm::uvec4 r;
  std::memcpy(&r[0], stream(g, "edges").bytes.data() + 16 * size_t(e), 16);
  return r;
}

// True when face f has a corner on `from` followed by one on `to`.
bool face_runs(const Mesh& m, uint32_t f, uint32_t from, uint32_t to) {
  const uint32_t b = m.face_begin[f], n = m.face_size(f);
  for (uint32_t i = 0; i < n; ++i)
    if (m.corner_vertex[b + i] == from && m.corner_vertex[b + (i + 1) % n] == to) return true;
  return false;
}

const Mesh& cube() {
  static const Mesh m = make_cube({1, 1, 1}, glm::ivec3(1));
  return m;
}

TEST(ProgramShadow, CubeHasSixteenVerticesSixPlanesAndTwelveEdgeRecords) {
  const std::vector<GeoBuffer> out = build_shadow(cube(), {});
  ASSERT_EQ(out.size(), 1u);
  const GeoBuffer& g = out[0];
  EXPECT_EQ(g.program, "shadow");
  EXPECT_EQ(g.material, 0u);
  ASSERT_EQ(g.vertex_count, 16u);
  ASSERT_EQ(g.layout.find("position")->format, VertexFormat::Float32x4);
  for (uint32_t i = 0; i < 8; ++i) {
    EXPECT_EQ(position(g, i), glm::vec4(cube().positions[i], 1.0f));
    EXPECT_EQ(position(g, 8 + i), glm::vec4(cube().positions[i], 0.0f));
  }
  ASSERT_EQ(g.streams.size(), 2u);
  EXPECT_EQ(g.streams[0].name, "planes");
  EXPECT_EQ(g.streams[0].count, 6u);
  EXPECT_EQ(g.streams[0].bytes.size(), 96u);
  EXPECT_EQ(g.streams[0].layout.find("plane")->format, VertexFormat::Float32x4);
  EXPECT_EQ(g.streams[1].name, "edges");
  EXPECT_EQ(g.streams[1].count, 12u);
  EXPECT_EQ(g.streams[1].bytes.size(), 192u);
  EXPECT_EQ(g.streams[1].layout.find("edge")->format, VertexFormat::Uint32x4);
  EXPECT_EQ(g.bounds_min, glm::vec3(-0.5f));
  EXPECT_EQ(g.bounds_max, glm::vec3(0.5f));
}

TEST(ProgramShadow, EveryCubeVertexLiesOnItsFacesPlanes) {
  const GeoBuffer g = build_shadow(cube(), {}).at(0);
  for (uint32_t f = 0; f < 6; ++f) {
    const glm::vec4 p = plane(g, f);
    EXPECT_NEAR(glm::length(glm::vec3(p)), 1.0f, 1e-6f);
    EXPECT_NEAR(p.w, -0.5f, 1e-6f);  // outward normals, half a unit out
    for (uint32_t c = cube().face_begin[f]; c < cube().face_begin[f + 1]; ++c)
      EXPECT_NEAR(glm::dot(glm::vec3(p), cube().positions[cube().corner_vertex[c]]) + p.w, 0.0f,
                  1e-6f);
  }
}

TEST(ProgramShadow, EdgeRecordsFacesRunTheEdgeInTheStatedDirections) {
  const GeoBuffer g = build_shadow(cube(), {}).at(0);
  for (uint32_t e = 0; e < 12; ++e) {
    const glm::uvec4 r = edge(g, e);
    EXPECT_LT(r.x, r.y);
    EXPECT_NE(r.z, r.w);
    EXPECT_TRUE(face_runs(cube(), r.z, r.x, r.y)) << "edge " << e;
    EXPECT_TRUE(face_runs(cube(), r.w, r.y, r.x)) << "edge " << e;
  }
}

TEST(ProgramShadow, CapTrianglesCoverTheFacesOverTheFirstCopy) {
  const GeoBuffer g = build_shadow(cube(), {}).at(0);
  EXPECT_EQ(g.index_source, IndexSource::Own);
  EXPECT_EQ(g.primitive, Primitive::Triangles);
  EXPECT_EQ(g.index_size, 2u);
  ASSERT_EQ(g.index_count, 36u);
  for (uint32_t t = 0; t < 12; ++t) {
    glm::vec3 p[3];
    for (uint32_t i = 0; i < 3; ++i) {
      const uint32_t v = index_at(g, 3 * t + i);
      ASSERT_LT(v, 8u);
      p[i] = cube().positions[v];
    }
    // Triangle t is half of face t / 2, wound the same way.
    const glm::vec3 n = glm::normalize(glm::cross(p[1] - p[0], p[2] - p[0]));
    EXPECT_NEAR(glm::distance(n, glm::vec3(plane(g, t / 2))), 0.0f, 1e-6f);
  }
}

TEST(ProgramShadow, OpenGridThrowsNamingTheOpenEdges) {
  try {
    build_shadow(make_grid({1, 1}, {2, 2}), {});
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("8 open (boundary) edges"), std::string::npos) << what;
    EXPECT_NE(what.find("between vertices 0 ("), std::string::npos) << what;
  }
}

TEST(ProgramShadow, NonManifoldEdgeThrowsNamingIt) {
  Mesh m = cube();
  m.add_face({m.corner_vertex[0], m.corner_vertex[1], m.corner_vertex[2]}, {}, {});
  m.corner_normal.clear();
  m.corner_uv0.clear();
  try {
    build_shadow(m, {});
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("non-manifold edge"), std::string::npos) << e.what();
  }
}

TEST(ProgramShadow, IndexWidthFollowsTwiceTheVertexCount) {
  // 200 * 199 + 2 = 39802 vertices: 79604 shadow vertices.
  const GeoBuffer wide = build_shadow(make_sphere(1, 200, 200), {}).at(0);
  EXPECT_EQ(wide.vertex_count, 79604u);
  EXPECT_EQ(wide.index_size, 4u);
  EXPECT_EQ(wide.indices.size(), size_t(wide.index_count) * 4);
  // 100 * 99 + 2 = 9902 vertices.
  const GeoBuffer narrow = build_shadow(make_sphere(1, 100, 100), {}).at(0);
  EXPECT_EQ(narrow.index_size, 2u);
  EXPECT_EQ(narrow.streams[1].count, 100u * 99 + 100u * 100);
}

std::vector<GeoBuffer> shadow_with_threads(const Mesh& m, int threads) {
  return kiln::test::on_threads(threads, [&] { return build_shadow(m, {}); });
}

TEST(ProgramShadow, SameBytesWhateverTheThreadCount) {
  const Mesh m = make_torus(2, 0.5f, 48, 96, 0, 360);
  const GeoBuffer one = shadow_with_threads(m, 1).at(0);
  const GeoBuffer many = shadow_with_threads(m, kiln::test::kManyThreads).at(0);
  EXPECT_EQ(one.vertices, many.vertices);
  EXPECT_EQ(one.indices, many.indices);
  ASSERT_EQ(one.streams.size(), many.streams.size());
  for (size_t i = 0; i < one.streams.size(); ++i)
    EXPECT_EQ(one.streams[i].bytes, many.streams[i].bytes);
}

TEST(ProgramShadow, InconsistentMeshThrowsAndEmptyMeshGivesNothing) {
  Mesh bad = cube();
  bad.corner_vertex[3] = 100;
  EXPECT_THROW(build_shadow(bad, {}), std::runtime_error);
  EXPECT_TRUE(build_shadow(Mesh{}, {}).empty());
}

}  // namespace
}  // namespace kiln
