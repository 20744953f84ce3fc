#include "baker/mesh/extrude.h"

#include <memory>
#include <variant>

#include <gtest/gtest.h>

#include "baker/mesh/face_geometry.h"
#include "baker/mesh/primitives.h"
#include "baker/mesh/select.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "support/mesh_fixtures.h"
#include "support/op_harness.h"

namespace {

using kiln::Mesh;

std::shared_ptr<Mesh> run_extrude(const Mesh& in, const nlohmann::json& overrides) {
  kiln::test::TestInputs inputs;
  inputs.add("in", std::make_shared<Mesh>(in));
  return std::get<std::shared_ptr<Mesh>>(kiln::test::run_op("mesh.extrude", overrides, inputs));
}

Mesh cube_with_selected_faces(int segments, std::vector<uint32_t> faces) {
  Mesh cube = kiln::make_cube(glm::vec3(1.0f), glm::ivec3(segments));
  std::vector<uint8_t> mask(cube.face_count(), 0);
  for (uint32_t f : faces) mask[f] = 1;
  kiln::apply_selection(cube, kiln::SelectTarget::faces, mask, kiln::SelectCombine::replace);
  return cube;
}

TEST(MeshExtrude, OneCubeFaceStaysClosedWithFourWallsPerSegment) {
  const Mesh cube = cube_with_selected_faces(1, {0});
  for (int segments : {1, 3}) {
    const auto out = run_extrude(cube, {{"distance", 0.5}, {"segments", segments}});
    ASSERT_EQ(kiln::mesh_consistency_error(*out), "");
    EXPECT_EQ(out->face_count(), 6u + 4u * segments);
    EXPECT_EQ(out->vertex_count(), 8u + 4u * segments);
    EXPECT_TRUE(kiln::test::is_closed_manifold(*out));
    kiln::test::expect_faces_outward(*out);
    // The cap moved by the distance along its normal.
    const glm::vec3 n = kiln::face_normal(cube, 0);
    for (uint32_t c = out->face_begin[0]; c < out->face_begin[1]; ++c) {
      const glm::vec3 p = out->positions[out->corner_vertex[c]];
      const glm::vec3 before = cube.positions[cube.corner_vertex[c]];
      EXPECT_NEAR(glm::length(p - (before + 0.5f * n)), 0.0f, 1e-6f);
    }
    // Only the cap stays selected.
    for (size_t f = 0; f < out->face_count(); ++f) EXPECT_EQ(out->face_selected[f], f == 0);
  }
}

TEST(MeshExtrude, AdjacentFacesExtrudeAsOneRegion) {
  // Two neighbouring faces of a 2x2-segment cube's side: their shared edge
  // gets no wall, so 6 border edges make 6 walls.
  Mesh cube = kiln::make_cube(glm::vec3(1.0f), glm::ivec3(2));
  std::vector<uint8_t> mask(cube.face_count(), 0);
  mask[0] = mask[1] = 1;  // first row of the first side
  kiln::apply_selection(cube, kiln::SelectTarget::faces, mask, kiln::SelectCombine::replace);
  const auto out = run_extrude(cube, {{"distance", 0.2}});
  EXPECT_EQ(out->face_count(), cube.face_count() + 6);
  EXPECT_TRUE(kiln::test::is_closed_manifold(*out));
  // A whole side of 4 faces: 8 border edges, the inner vertex moves without walls.
  mask.assign(cube.face_count(), 0);
  mask[0] = mask[1] = mask[2] = mask[3] = 1;
  kiln::apply_selection(cube, kiln::SelectTarget::faces, mask, kiln::SelectCombine::replace);
  const auto side = run_extrude(cube, {{"distance", 0.2}});
  EXPECT_EQ(side->face_count(), cube.face_count() + 8);
  EXPECT_EQ(side->vertex_count(), cube.vertex_count() + 8);
  EXPECT_TRUE(kiln::test::is_closed_manifold(*side));
  kiln::test::expect_faces_outward(*side);
}

TEST(MeshExtrude, SeparateRegionsMoveAlongTheirOwnNormals) {
  const Mesh cube = cube_with_selected_faces(1, {0, 1});  // +X and -X sides
  const auto out = run_extrude(cube, {{"distance", 1.0}});
  EXPECT_EQ(out->face_count(), 6u + 8u);
  EXPECT_TRUE(kiln::test::is_closed_manifold(*out));
  float min_x = 0, max_x = 0;
  for (const glm::vec3& p : out->positions) {
    min_x = std::min(min_x, p.x);
    max_x = std::max(max_x, p.x);
  }
  EXPECT_FLOAT_EQ(max_x, 1.5f);
  EXPECT_FLOAT_EQ(min_x, -1.5f);
}

TEST(MeshExtrude, DirectionInsetAndScaleShapeTheCap) {
  const Mesh cube = cube_with_selected_faces(1, {0});
  const auto out = run_extrude(cube, {{"along", "direction"},
                                      {"direction", {0, 1, 0}},
                                      {"distance", 2.0},
                                      {"inset", 0.5},
                                      {"scale", 0.5}});
  EXPECT_EQ(out->face_count(), 6u + 8u);  // inset ring + one segment
  EXPECT_TRUE(kiln::test::is_closed_manifold(*out));
  // Cap centre moved from (0.5, 0, 0) up by 2; half size from the inset,
  // half again from the scale.
  for (uint32_t c = out->face_begin[0]; c < out->face_begin[1]; ++c) {
    const glm::vec3 p = out->positions[out->corner_vertex[c]];
    EXPECT_NEAR(p.x, 0.5f, 1e-6f);
    EXPECT_NEAR(std::abs(p.y - 2.0f), 0.125f, 1e-6f);
    EXPECT_NEAR(std::abs(p.z), 0.125f, 1e-6f);
  }
}

TEST(MeshExtrude, NothingSelectedChangesNothing) {
  const Mesh cube = kiln::make_cube(glm::vec3(1.0f), glm::ivec3(1));
  const auto out = run_extrude(cube, {});
  EXPECT_EQ(out->positions, cube.positions);
  EXPECT_EQ(out->corner_vertex, cube.corner_vertex);
}

TEST(MeshExtrude, WallsCarryUvsNormalsAndMaterial) {
  Mesh cube = cube_with_selected_faces(1, {2});
  cube.face_material[2] = 7;
  const auto out = run_extrude(cube, {{"distance", 0.3}});
  ASSERT_EQ(out->corner_uv0.size(), out->corner_count());
  ASSERT_EQ(out->corner_normal.size(), out->corner_count());
  for (size_t f = 6; f < out->face_count(); ++f) {
    EXPECT_EQ(out->face_material[f], 7u);
    const glm::vec3 n = out->corner_normal[out->face_begin[f]];
    EXPECT_NEAR(std::abs(n.y), 0.0f, 1e-6f);  // the top's walls are vertical
    EXPECT_NEAR(glm::length(n), 1.0f, 1e-6f);
  }
}

}  // namespace
