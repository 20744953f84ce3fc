// PreviewBuilder: each program's GeoBuffers become the glTF geometry a viewer
// should see.
#include <algorithm>
#include <set>
#include <tuple>

#include <gtest/gtest.h>

#include "baker/bake/preview.h"
#include "baker/mesh/primitives.h"
#include "packer/programs.h"

namespace {

using kiln::GltfMode;
using kiln::GltfPrimitive;
using kiln::Mesh;

// The one mesh's primitives of `mesh` under `program`.
std::vector<GltfPrimitive> preview(const Mesh& mesh, const std::string& program,
                                   kiln::ProgramOptions options = {}) {
  options.program = program;
  const std::vector<kiln::GeoBuffer> geobuffers = kiln::build_program(mesh, options);
  const kiln::GltfMesh shown =
      kiln::preview_gltf_mesh({"x", program, "op", "hash", &geobuffers, {nullptr}, false});
  EXPECT_EQ(shown.extras["program"], program);
  return shown.primitives;
}

// One vertex at (1, 2, 3) with the given normal, in a mesh with one face so
// that sprites have a slot.
Mesh one_point(glm::vec3 normal) {
  Mesh m;
  m.positions = {{1.0f, 2.0f, 3.0f}, {5.0f, 2.0f, 3.0f}, {1.0f, 6.0f, 3.0f}};
  m.add_face({0, 1, 2}, {normal, normal, normal}, {{0, 0}, {1, 0}, {0, 1}});
  return m;
}

TEST(PreviewBuilder, SpritesAreQuadsOfTheirSizeFacingTheirNormal) {
  kiln::ProgramOptions o;
  o.sprite_size = 2.0f;
  for (const glm::vec3 n : {glm::vec3(0, 0, 1), glm::vec3(0, 1, 0), glm::vec3(0.6f, 0, 0.8f)}) {
    SCOPED_TRACE(n.x * 100 + n.y * 10 + n.z);
    const std::vector<GltfPrimitive> prims = preview(one_point(n), "sprites", o);
    ASSERT_EQ(prims.size(), 1u);
    const GltfPrimitive& p = prims[0];
    ASSERT_EQ(p.positions.size(), 12u);  // three vertices, four corners each
    ASSERT_EQ(p.indices.size(), 18u);
    // The first quad: centred on vertex 0, in the plane through it
    // perpendicular to n, with sides of 2 (diagonals of 2 * sqrt(2)).
    glm::vec3 centre(0.0f);
    for (int c = 0; c < 4; ++c) centre += p.positions[c] / 4.0f;
    EXPECT_NEAR(glm::distance(centre, glm::vec3(1, 2, 3)), 0.0f, 1e-5f);
    for (int c = 0; c < 4; ++c) {
      EXPECT_NEAR(glm::dot(p.positions[c] - centre, n), 0.0f, 1e-5f);
      EXPECT_NEAR(glm::distance(p.positions[c], p.positions[(c + 1) % 4]), 2.0f, 1e-5f);
      EXPECT_NEAR(glm::length(p.normals[c] - n), 0.0f, 1e-5f);
    }
    // Both triangles wind counter-clockwise seen from the front.
    for (int t = 0; t < 2; ++t) {
      const glm::vec3 a = p.positions[p.indices[3 * t]], b = p.positions[p.indices[3 * t + 1]],
                      c = p.positions[p.indices[3 * t + 2]];
      EXPECT_GT(glm::dot(glm::cross(b - a, c - a), n), 0.0f);
    }
  }
}

TEST(PreviewBuilder, TreesStandUprightOnTheirPoint) {
  kiln::ProgramOptions o;
  o.sprite_size = 3.0f;
  const std::vector<GltfPrimitive> prims = preview(one_point({0, 1, 0}), "trees", o);
  ASSERT_EQ(prims.size(), 1u);
  const GltfPrimitive& p = prims[0];
  // Corners (-1, 0), (1, 0), (1, 1), (-1, 1): base on the point, 3 wide and
  // tall, facing +Z since the normal has no horizontal part.
  EXPECT_NEAR(glm::distance(p.positions[0], glm::vec3(-0.5f, 2.0f, 3.0f)), 0.0f, 1e-5f);
  EXPECT_NEAR(glm::distance(p.positions[1], glm::vec3(2.5f, 2.0f, 3.0f)), 0.0f, 1e-5f);
  EXPECT_NEAR(glm::distance(p.positions[2], glm::vec3(2.5f, 5.0f, 3.0f)), 0.0f, 1e-5f);
  EXPECT_NEAR(glm::distance(p.positions[3], glm::vec3(-0.5f, 5.0f, 3.0f)), 0.0f, 1e-5f);
  EXPECT_EQ(p.normals[0], glm::vec3(0, 0, 1));
}

// The set of undirected edges of a line primitive, by position.
std::set<std::pair<std::tuple<float, float, float>, std::tuple<float, float, float>>> segments(
    const GltfPrimitive& p) {
  std::set<std::pair<std::tuple<float, float, float>, std::tuple<float, float, float>>> out;
  for (size_t i = 0; i + 1 < p.indices.size(); i += 2) {
    glm::vec3 a = p.positions[p.indices[i]], b = p.positions[p.indices[i + 1]];
    auto ta = std::make_tuple(a.x, a.y, a.z), tb = std::make_tuple(b.x, b.y, b.z);
    out.insert(ta < tb ? std::make_pair(ta, tb) : std::make_pair(tb, ta));
  }
  return out;
}

TEST(PreviewBuilder, EdgeProgramsAreTheMeshEdgesAsLines) {
  const Mesh cube = kiln::make_cube(glm::vec3(1.0f), glm::ivec3(1));
  for (const char* program : {"thicklines", "outlines", "finns"}) {
    SCOPED_TRACE(program);
    const std::vector<GltfPrimitive> prims = preview(cube, program);
    ASSERT_EQ(prims.size(), 1u);
    EXPECT_EQ(prims[0].mode, GltfMode::lines);
    EXPECT_TRUE(prims[0].normals.empty());
    const auto edges = segments(prims[0]);
    EXPECT_EQ(edges.size(), 12u) << "a cube has 12 edges";
    EXPECT_EQ(prims[0].indices.size(), 24u) << "each once";
    for (const auto& [a, b] : edges) {
      // Every edge joins two corners that differ in exactly one coordinate.
      const int differ = (std::get<0>(a) != std::get<0>(b)) + (std::get<1>(a) != std::get<1>(b)) +
                         (std::get<2>(a) != std::get<2>(b));
      EXPECT_EQ(differ, 1);
    }
  }
}

TEST(PreviewBuilder, ShadowIsTheClosedCasterWithoutItsCopyAtInfinity) {
  const Mesh cube = kiln::make_cube(glm::vec3(2.0f), glm::ivec3(1));
  const std::vector<GltfPrimitive> prims = preview(cube, "shadow");
  ASSERT_EQ(prims.size(), 1u);
  EXPECT_EQ(prims[0].mode, GltfMode::triangles);
  EXPECT_EQ(prims[0].positions.size(), cube.vertex_count());
  EXPECT_EQ(prims[0].indices.size(), 36u);
  EXPECT_TRUE(prims[0].normals.empty());
  EXPECT_EQ(prims[0].material, -1);
}

TEST(PreviewBuilder, QuantisedStaticShowsWhatThePackDecodesTo) {
  const Mesh sphere = kiln::make_icosphere(1.5f, 2);
  kiln::ProgramOptions q;
  q.position = kiln::PositionStorage::unorm16;
  q.normal = kiln::NormalStorage::oct16;
  q.uv = kiln::UvStorage::float16;
  kiln::ProgramOptions float32;
  kiln::use_float32_storage(float32);
  const std::vector<GltfPrimitive> exact = preview(sphere, "static", float32);
  const std::vector<GltfPrimitive> packed = preview(sphere, "static", q);
  ASSERT_EQ(exact.size(), 1u);
  ASSERT_EQ(packed.size(), 1u);
  ASSERT_EQ(packed[0].positions.size(), exact[0].positions.size());
  float worst = 0.0f;
  for (size_t v = 0; v < exact[0].positions.size(); ++v) {
    EXPECT_NEAR(glm::length(packed[0].normals[v]), 1.0f, 1e-3f);
    worst = std::max(worst, glm::distance(packed[0].positions[v], exact[0].positions[v]));
  }
  EXPECT_GT(worst, 0.0f) << "decoded from unorm16, not the float mesh";
  EXPECT_LT(worst, 3.0f / 65535.0f * 2.0f);
}

}  // namespace
