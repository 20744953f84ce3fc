// The `thicklines` GeoBuffer program: one quad per edge, ends and sides,
// quad triangles, slots, index width.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <set>
#include <stdexcept>
#include <vector>

#include "baker/mesh/primitives.h"
#include "packer/program_lines.h"
#include "support/geobuffer_reading.h"

namespace kiln {
namespace {

using test::index_at;
using test::read_attribute;
using test::read_attribute3;

TEST(ProgramThicklines, CubeGivesTwelveQuadsWhoseOtherEndIsTheOppositeEnd) {
  const std::vector<GeoBuffer> out = build_thicklines(make_cube({1, 1, 1}, glm::ivec3(1)), {});
  ASSERT_EQ(out.size(), 1u);
  const GeoBuffer& g = out[0];
  EXPECT_EQ(g.program, "thicklines");
  EXPECT_EQ(g.primitive, Primitive::Triangles);
  EXPECT_EQ(g.index_source, IndexSource::Own);
  ASSERT_EQ(g.vertex_count, 48u);
  EXPECT_EQ(g.vertices.size(), 48u * g.layout.stride);
  ASSERT_EQ(g.index_count, 72u);
  EXPECT_EQ(g.index_size, 2u);
  EXPECT_EQ(g.indices.size(), 144u);
  EXPECT_EQ(g.bounds_min, glm::vec3(-0.5f));
  EXPECT_EQ(g.bounds_max, glm::vec3(0.5f));
  std::set<std::vector<float>> edges;
  for (uint32_t q = 0; q < 12; ++q) {
    const uint32_t v = 4 * q;
    const glm::vec3 a = read_attribute3(g, v, "position"),
                    b = read_attribute3(g, v + 1, "position");
    EXPECT_FLOAT_EQ(glm::length(b - a), 1.0f);
    edges.insert({a.x, a.y, a.z, b.x, b.y, b.z});
    // (A, B, -1), (B, A, +1), (B, A, -1), (A, B, +1): side is relative to
    // position -> other_end, so both ends of each long side agree.
    EXPECT_EQ(read_attribute3(g, v + 2, "position"), b);
    EXPECT_EQ(read_attribute3(g, v + 3, "position"), a);
    EXPECT_EQ(read_attribute3(g, v, "other_end"), b);
    EXPECT_EQ(read_attribute3(g, v + 1, "other_end"), a);
    EXPECT_EQ(read_attribute3(g, v + 2, "other_end"), a);
    EXPECT_EQ(read_attribute3(g, v + 3, "other_end"), b);
    EXPECT_EQ(read_attribute(g, v, "side").x, -1.0f);
    EXPECT_EQ(read_attribute(g, v + 1, "side").x, 1.0f);
    EXPECT_EQ(read_attribute(g, v + 2, "side").x, -1.0f);
    EXPECT_EQ(read_attribute(g, v + 3, "side").x, 1.0f);
    const uint32_t expected[6] = {v, v + 1, v + 2, v, v + 2, v + 3};
    for (uint32_t i = 0; i < 6; ++i) EXPECT_EQ(index_at(g, 6 * q + i), expected[i]);
  }
  EXPECT_EQ(edges.size(), 12u);
}

TEST(ProgramThicklines, WidenedQuadsAreCounterClockwiseUnderOneRuleForEveryVertex) {
  // A triangle in the XY plane seen from +Z: screen = xy. Every vertex moves
  // by side * perp(normalize(other_end - position)), perp(d) = (-d.y, d.x).
  Mesh m;
  m.positions = {{0, 0, 0}, {4, 1, 0}, {1, 3, 0}};
  m.add_face({0, 1, 2}, {}, {});
  const GeoBuffer g = build_thicklines(m, {}).at(0);
  ASSERT_EQ(g.vertex_count, 12u);
  std::vector<glm::vec2> screen(g.vertex_count);
  for (uint32_t v = 0; v < g.vertex_count; ++v) {
    const glm::vec2 p(read_attribute3(g, v, "position")), q(read_attribute3(g, v, "other_end"));
    const glm::vec2 d = glm::normalize(q - p);
    screen[v] = p + 0.1f * read_attribute(g, v, "side").x * glm::vec2(-d.y, d.x);
  }
  for (uint32_t t = 0; t < g.index_count / 3; ++t) {
    const glm::vec2 a = screen[index_at(g, 3 * t)], b = screen[index_at(g, 3 * t + 1)],
                    c = screen[index_at(g, 3 * t + 2)];
    const float area2 = (b.x - a.x) * (c.y - a.y) - (b.y - a.y) * (c.x - a.x);
    // Each triangle is half of a 0.2-wide band along an edge of length >= 3.
    EXPECT_GT(area2, 0.2f * 3.0f * 0.9f) << "triangle " << t;
  }
}

TEST(ProgramThicklines, IndexWidthSwitchesAbove65535Vertices) {
  // A 90 x 90 grid has 2 * 90 * 91 = 16380 edges: 65520 vertices; 91 x 91
  // has 16744 edges: 66976 vertices.
  const GeoBuffer narrow = build_thicklines(make_grid({1, 1}, {90, 90}), {}).at(0);
  ASSERT_EQ(narrow.vertex_count, 65520u);
  EXPECT_EQ(narrow.index_size, 2u);
  const GeoBuffer wide = build_thicklines(make_grid({1, 1}, {91, 91}), {}).at(0);
  ASSERT_EQ(wide.vertex_count, 66976u);
  EXPECT_EQ(wide.index_size, 4u);
  EXPECT_EQ(wide.indices.size(), size_t(wide.index_count) * 4);
  EXPECT_EQ(index_at(wide, wide.index_count - 1), wide.vertex_count - 1);
}

TEST(ProgramThicklines, EachSlotHasTheEdgesOfItsFaces) {
  Mesh m = make_cube({1, 1, 1}, glm::ivec3(1));
  m.face_material[0] = 2;
  const std::vector<GeoBuffer> out = build_thicklines(m, {});
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].material, 0u);
  EXPECT_EQ(out[0].vertex_count, 48u);
  EXPECT_EQ(out[1].material, 2u);
  EXPECT_EQ(out[1].vertex_count, 16u);
  EXPECT_EQ(out[1].index_count, 24u);
}

TEST(ProgramThicklines, InconsistentMeshThrows) {
  Mesh bad = make_cube({1, 1, 1}, glm::ivec3(1));
  bad.face_material.pop_back();
  EXPECT_THROW(build_thicklines(bad, {}), std::runtime_error);
}

}  // namespace
}  // namespace kiln
