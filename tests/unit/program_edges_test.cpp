// The `outlines` and `finns` GeoBuffer programs: edge sets, face normals,
// boundary and non-manifold flags, slots, smooth end normals, determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <set>
#include <stdexcept>
#include <utility>
#include <vector>


#include "baker/mesh/primitives.h"
#include "packer/program_edges.h"
#include "support/geobuffer_reading.h"
#include "support/threads.h"

namespace kiln {
namespace {

using test::index_at;
using test::read_attribute;
using test::read_attribute3;

Mesh unit_cube() {
  return make_cube({1, 1, 1}, glm::ivec3(1));
}

TEST(ProgramOutlines, CubeHasTwelveEdgesEachBetweenTwoDistinctFaces) {
  const std::vector<GeoBuffer> out = build_outlines(unit_cube(), {});
  ASSERT_EQ(out.size(), 1u);
  const GeoBuffer& g = out[0];
  EXPECT_EQ(g.program, "outlines");
  EXPECT_EQ(g.primitive, Primitive::Lines);
  EXPECT_EQ(g.material, 0u);
  EXPECT_EQ(g.vertex_count, 24u);
  EXPECT_EQ(g.vertices.size(), 24u * g.layout.stride);
  EXPECT_EQ(g.index_source, IndexSource::Own);
  EXPECT_EQ(g.index_size, 2u);
  ASSERT_EQ(g.index_count, 24u);
  EXPECT_EQ(g.bounds_min, glm::vec3(-0.5f));
  EXPECT_EQ(g.bounds_max, glm::vec3(0.5f));
  std::set<std::pair<std::vector<float>, std::vector<float>>> ends;
  for (uint32_t e = 0; e < 12; ++e) {
    EXPECT_EQ(index_at(g, 2 * e), 2 * e);
    EXPECT_EQ(index_at(g, 2 * e + 1), 2 * e + 1);
    const glm::vec3 a = read_attribute3(g, 2 * e, "position"),
                    b = read_attribute3(g, 2 * e + 1, "position");
    ends.insert({{a.x, a.y, a.z}, {b.x, b.y, b.z}});
    EXPECT_FLOAT_EQ(glm::length(b - a), 1.0f) << "edge " << e;
    for (uint32_t end : {2 * e, 2 * e + 1}) {
      const glm::vec3 n0 = read_attribute3(g, end, "face_normal0"),
                      n1 = read_attribute3(g, end, "face_normal1");
      EXPECT_EQ(read_attribute(g, end, "edge_flags").x, 0.0f);
      EXPECT_NEAR(glm::length(n0), 1.0f, 1e-6f);
      EXPECT_NEAR(glm::length(n1), 1.0f, 1e-6f);
      EXPECT_NEAR(glm::dot(n0, n1), 0.0f, 1e-6f) << "edge " << e << " faces are not distinct";
      // Both faces hold both ends: each end lies on each face's plane.
      for (const glm::vec3& p : {a, b}) {
        EXPECT_NEAR(glm::dot(n0, p), 0.5f, 1e-6f);
        EXPECT_NEAR(glm::dot(n1, p), 0.5f, 1e-6f);
      }
    }
    EXPECT_EQ(read_attribute3(g, 2 * e, "face_normal0"),
              read_attribute3(g, 2 * e + 1, "face_normal0"));
  }
  EXPECT_EQ(ends.size(), 12u);
}

TEST(ProgramOutlines, GridBoundaryEdgesAreFlaggedWithTheirOneFaceTwice) {
  const GeoBuffer g = build_outlines(make_grid({2, 2}, {2, 2}), {}).at(0);
  ASSERT_EQ(g.vertex_count, 24u);  // 12 edges
  int boundary = 0;
  for (uint32_t e = 0; e < 12; ++e) {
    const float flag = read_attribute(g, 2 * e, "edge_flags").x;
    const glm::vec3 n0 = read_attribute3(g, 2 * e, "face_normal0"),
                    n1 = read_attribute3(g, 2 * e, "face_normal1");
    EXPECT_NEAR(glm::distance(n0, glm::vec3(0, 1, 0)), 0.0f, 1e-6f);
    if (flag == 1.0f) {
      ++boundary;
      EXPECT_EQ(n0, n1);
    } else {
      EXPECT_EQ(flag, 0.0f);
    }
  }
  EXPECT_EQ(boundary, 8);
}

TEST(ProgramOutlines, NonManifoldEdgeUsesItsFirstTwoFacesAndFlagTwo) {
  // Three triangles on the edge 0-1.
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {0, -1, 0}};
  m.add_face({0, 1, 2}, {}, {});
  m.add_face({1, 0, 3}, {}, {});
  m.add_face({0, 1, 4}, {}, {});
  const GeoBuffer g = build_outlines(m, {}).at(0);
  bool found = false;
  for (uint32_t e = 0; e < g.vertex_count / 2; ++e) {
    const glm::vec3 a = read_attribute3(g, 2 * e, "position"),
                    b = read_attribute3(g, 2 * e + 1, "position");
    if (a == glm::vec3(0, 0, 0) && b == glm::vec3(1, 0, 0)) {
      found = true;
      EXPECT_EQ(read_attribute(g, 2 * e, "edge_flags").x, 2.0f);
      EXPECT_EQ(read_attribute3(g, 2 * e, "face_normal0"), glm::vec3(0, 0, 1));
      EXPECT_EQ(read_attribute3(g, 2 * e, "face_normal1"), glm::vec3(0, 1, 0));
    } else {
      EXPECT_EQ(read_attribute(g, 2 * e, "edge_flags").x, 1.0f);
    }
  }
  EXPECT_TRUE(found);
}

TEST(ProgramOutlines, EachSlotHasTheEdgesOfItsFaces) {
  Mesh m = unit_cube();
  m.face_material[2] = 3;
  const std::vector<GeoBuffer> out = build_outlines(m, {});
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].material, 0u);
  EXPECT_EQ(out[0].vertex_count, 24u);  // five sides still touch all 12 edges
  EXPECT_EQ(out[1].material, 3u);
  EXPECT_EQ(out[1].vertex_count, 8u);  // one side's 4 edges
  for (uint32_t v = 0; v < 8; ++v)
    EXPECT_EQ(read_attribute(out[1], v, "edge_flags").x, 0.0f)
        << "normals come from the whole mesh";
}

TEST(ProgramOutlines, InconsistentMeshThrowsAndEmptyMeshGivesNothing) {
  Mesh bad = unit_cube();
  bad.corner_vertex[0] = 99;
  EXPECT_THROW(build_outlines(bad, {}), std::runtime_error);
  EXPECT_THROW(build_finns(bad, {}), std::runtime_error);
  EXPECT_TRUE(build_outlines(Mesh{}, {}).empty());
}

TEST(ProgramFinns, CubeHasTheOutlineEdgesPlusUnitSmoothVertexNormals) {
  const GeoBuffer outlines = build_outlines(unit_cube(), {}).at(0);
  const GeoBuffer g = build_finns(unit_cube(), {}).at(0);
  EXPECT_EQ(g.program, "finns");
  EXPECT_EQ(g.primitive, Primitive::Lines);
  ASSERT_EQ(g.vertex_count, 24u);
  EXPECT_EQ(g.indices, outlines.indices);
  EXPECT_EQ(g.layout.stride, outlines.layout.stride + 12);
  for (uint32_t v = 0; v < 24; ++v) {
    EXPECT_EQ(
        std::memcmp(g.vertices.data() + v * g.layout.stride,
                    outlines.vertices.data() + v * outlines.layout.stride, outlines.layout.stride),
        0)
        << "vertex " << v;
    const glm::vec3 n = read_attribute3(g, v, "vertex_normal");
    EXPECT_NEAR(glm::length(n), 1.0f, 1e-5f);
    // Three right angles around each cube corner weigh equally.
    const glm::vec3 expected = glm::normalize(glm::sign(read_attribute3(g, v, "position")));
    EXPECT_NEAR(glm::distance(n, expected), 0.0f, 1e-5f) << "vertex " << v;
  }
}

std::vector<GeoBuffer> finns_with_threads(const Mesh& m, int threads) {
  return kiln::test::on_threads(threads, [&] { return build_finns(m, {}); });
}

TEST(ProgramFinns, SameBytesWhateverTheThreadCount) {
  Mesh m = make_sphere(1.0f, 96, 64);
  for (size_t f = 0; f < m.face_count(); f += 7) m.face_material[f] = 1;
  const std::vector<GeoBuffer> one = finns_with_threads(m, 1);
  const std::vector<GeoBuffer> many = finns_with_threads(m, kiln::test::kManyThreads);
  ASSERT_EQ(one.size(), 2u);
  ASSERT_EQ(many.size(), 2u);
  for (size_t i = 0; i < one.size(); ++i) {
    EXPECT_EQ(one[i].vertices, many[i].vertices);
    EXPECT_EQ(one[i].indices, many[i].indices);
  }
}

}  // namespace
}  // namespace kiln
