// The `sprites` and `trees` GeoBuffer programs: quads per point and per face
// centre, corner and UV order, slots, colours, bounds, index width.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "baker/mesh/primitives.h"
#include "packer/program_sprites.h"
#include "support/geobuffer_reading.h"

namespace kiln {
namespace {

using test::read_attribute;
using test::read_attribute2;
using test::read_attribute3;

// n points on a line, no faces.
Mesh points(uint32_t n) {
  Mesh m;
  for (uint32_t i = 0; i < n; ++i) m.positions.push_back({float(i), 2.0f, -1.0f});
  return m;
}

ProgramOptions sized(float size, SpriteSource source = SpriteSource::vertices) {
  ProgramOptions o;
  o.sprite_size = size;
  o.sprite_source = source;
  return o;
}

TEST(ProgramSprites, NPointsMakeNQuadsOverTheSharedQuadIndices) {
  const std::vector<GeoBuffer> out = build_sprites(points(5), sized(0.5f));
  ASSERT_EQ(out.size(), 1u);
  const GeoBuffer& g = out[0];
  EXPECT_EQ(g.program, "sprites");
  EXPECT_EQ(g.material, 0u);
  EXPECT_EQ(g.primitive, Primitive::Triangles);
  EXPECT_EQ(g.vertex_count, 20u);
  EXPECT_EQ(g.vertices.size(), 20u * g.layout.stride);
  EXPECT_EQ(g.index_source, IndexSource::SharedQuads);
  EXPECT_EQ(g.index_count, 30u);
  EXPECT_EQ(g.index_size, 2u);
  EXPECT_TRUE(g.indices.empty());
  EXPECT_EQ(g.layout.find("color0"), nullptr);
  const glm::vec2 corners[4] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  const glm::vec2 uvs[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  for (uint32_t q = 0; q < 5; ++q)
    for (uint32_t i = 0; i < 4; ++i) {
      const uint32_t v = 4 * q + i;
      EXPECT_EQ(read_attribute3(g, v, "center"), glm::vec3(float(q), 2.0f, -1.0f));
      EXPECT_EQ(read_attribute2(g, v, "corner"), corners[i]);
      EXPECT_EQ(read_attribute2(g, v, "uv0"), uvs[i]);
      EXPECT_EQ(read_attribute(g, v, "size").x, 0.5f);
      EXPECT_EQ(read_attribute3(g, v, "normal"), glm::vec3(0, 0, 1));  // no faces: +Z
    }
  // Any turn of a quad of side 0.5 stays within 0.25 * sqrt 2 of its centre.
  const float r = 0.25f * std::sqrt(2.0f);
  EXPECT_NEAR(g.bounds_min.x, -r, 1e-6f);
  EXPECT_NEAR(g.bounds_max.x, 4 + r, 1e-6f);
  EXPECT_NEAR(g.bounds_min.y, 2 - r, 1e-6f);
  EXPECT_NEAR(g.bounds_max.z, -1 + r, 1e-6f);
}

TEST(ProgramSprites, FaceCentreSpritesOfACubeSitAtTheFaceCentres) {
  const GeoBuffer g =
      build_sprites(make_cube({2, 2, 2}, glm::ivec3(1)), sized(1, SpriteSource::faces)).at(0);
  ASSERT_EQ(g.vertex_count, 24u);
  EXPECT_EQ(g.index_count, 36u);
  std::vector<glm::vec3> centres;
  for (uint32_t q = 0; q < 6; ++q) {
    const glm::vec3 c = read_attribute3(g, 4 * q, "center");
    const glm::vec3 n = read_attribute3(g, 4 * q, "normal");
    // The centre of a side of the 2-cube is its unit normal.
    EXPECT_NEAR(glm::distance(c, n), 0.0f, 1e-6f) << "face " << q;
    EXPECT_NEAR(glm::length(c), 1.0f, 1e-6f);
    for (uint32_t i = 1; i < 4; ++i) EXPECT_EQ(read_attribute3(g, 4 * q + i, "center"), c);
    for (const glm::vec3& other : centres) EXPECT_GT(glm::distance(c, other), 1.0f);
    centres.push_back(c);
  }
}

TEST(ProgramTrees, CornersStandOnThePointAndBoundsTurnAboutY) {
  const GeoBuffer g = build_trees(points(2), sized(2.0f)).at(0);
  EXPECT_EQ(g.program, "trees");
  EXPECT_EQ(g.index_source, IndexSource::SharedQuads);
  ASSERT_EQ(g.vertex_count, 8u);
  const glm::vec2 corners[4] = {{-1, 0}, {1, 0}, {1, 1}, {-1, 1}};
  const glm::vec2 uvs[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  for (uint32_t v = 0; v < 8; ++v) {
    EXPECT_EQ(read_attribute2(g, v, "corner"), corners[v % 4]);
    EXPECT_EQ(read_attribute2(g, v, "uv0"), uvs[v % 4]);
  }
  // Width 2 turning about +Y, height 2 above the base.
  EXPECT_EQ(g.bounds_min, glm::vec3(-1, 2, -2));
  EXPECT_EQ(g.bounds_max, glm::vec3(2, 4, 0));
}

TEST(ProgramSprites, AVertexGoesToTheLowestSlotOfItsFacesAndUnusedOnesToSlotZero) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {5, 5, 5}};
  m.add_face({0, 1, 2}, {}, {}, 4);
  m.add_face({0, 2, 3}, {}, {}, 2);
  const std::vector<GeoBuffer> out = build_sprites(m, {});
  ASSERT_EQ(out.size(), 3u);
  EXPECT_EQ(out[0].material, 0u);  // vertex 4
  ASSERT_EQ(out[0].vertex_count, 4u);
  EXPECT_EQ(read_attribute3(out[0], 0, "center"), glm::vec3(5));
  EXPECT_EQ(out[1].material, 2u);  // vertices 0, 2, 3
  ASSERT_EQ(out[1].vertex_count, 12u);
  EXPECT_EQ(read_attribute3(out[1], 4, "center"), glm::vec3(1, 1, 0));
  EXPECT_EQ(out[2].material, 4u);  // vertex 1
  ASSERT_EQ(out[2].vertex_count, 4u);
  EXPECT_EQ(read_attribute3(out[2], 0, "center"), glm::vec3(1, 0, 0));
  EXPECT_NEAR(glm::distance(read_attribute3(out[1], 0, "normal"), glm::vec3(0, 0, 1)), 0.0f, 1e-6f);
}

TEST(ProgramSprites, ColoursComeFromTheFirstCornerOrTheFaceMean) {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {3, 3, 3}};
  m.add_face({0, 1, 2}, {}, {});
  m.add_face({2, 1, 0}, {}, {});
  m.corner_color = {{1, 0, 0, 1}, {0, 1, 0, 1}, {0, 0, 1, 1},
                    {0, 0, 0, 0}, {0, 0, 0, 0}, {0, 0, 0, 0}};
  const GeoBuffer g = build_sprites(m, {}).at(0);
  ASSERT_NE(g.layout.find("color0"), nullptr);
  EXPECT_EQ(read_attribute(g, 0, "color0"), glm::vec4(1, 0, 0, 1));
  EXPECT_EQ(read_attribute(g, 4, "color0"), glm::vec4(0, 1, 0, 1));
  EXPECT_EQ(read_attribute(g, 8, "color0"), glm::vec4(0, 0, 1, 1));
  EXPECT_EQ(read_attribute(g, 12, "color0"), glm::vec4(1));  // unused: opaque white
  const GeoBuffer f = build_sprites(m, sized(1, SpriteSource::faces)).at(0);
  ASSERT_EQ(f.vertex_count, 8u);
  EXPECT_NEAR(
      glm::distance(read_attribute(f, 0, "color0"), glm::vec4(1.0f / 3, 1.0f / 3, 1.0f / 3, 1)), 0,
      1e-6f);
  EXPECT_EQ(read_attribute(f, 4, "color0"), glm::vec4(0));
}

TEST(ProgramSprites, IndexWidthSwitchesAbove65535Vertices) {
  // 126 x 126 quads: 16129 points, 64516 vertices; 127 x 127: 16384, 65536.
  const GeoBuffer narrow = build_sprites(make_grid({1, 1}, {126, 126}), {}).at(0);
  EXPECT_EQ(narrow.vertex_count, 64516u);
  EXPECT_EQ(narrow.index_size, 2u);
  const GeoBuffer wide = build_sprites(make_grid({1, 1}, {127, 127}), {}).at(0);
  EXPECT_EQ(wide.vertex_count, 65536u);
  EXPECT_EQ(wide.index_size, 4u);
  EXPECT_EQ(wide.index_count, 6u * 16384u);
}

TEST(ProgramSprites, InconsistentMeshThrows) {
  Mesh bad = make_cube({1, 1, 1}, glm::ivec3(1));
  bad.corner_vertex.back() = 8;
  EXPECT_THROW(build_sprites(bad, {}), std::runtime_error);
  EXPECT_THROW(build_trees(bad, {}), std::runtime_error);
}

}  // namespace
}  // namespace kiln
