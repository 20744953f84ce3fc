// mesh.tangents: the op around mikktspace_tangents, and its input checks.
#include <cmath>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "baker/mesh/primitives.h"
#include "baker/mesh/tangents.h"
#include "baker/ops/op_context.h"
#include "support/mesh_fixtures.h"

namespace {

using kiln::Mesh;

// The message of the OpError mesh.tangents throws on `in` (empty if none).
std::string tangents_error(const Mesh& in) {
  try {
    kiln::test::run_mesh_op("mesh.tangents", in, {});
  } catch (const kiln::OpError& e) {
    return e.what();
  }
  return "";
}

TEST(TangentsOp, WritesTheMikkTSpaceTangentsOfEveryCorner) {
  const Mesh sphere = kiln::make_sphere(0.5f, 12, 6);
  ASSERT_TRUE(sphere.corner_tangent.empty());
  const Mesh out = kiln::test::run_mesh_op("mesh.tangents", sphere, {});
  EXPECT_EQ(out.corner_tangent, kiln::mikktspace_tangents(sphere));
  EXPECT_EQ(out.positions, sphere.positions);
  EXPECT_EQ(out.corner_normal, sphere.corner_normal);
  EXPECT_EQ(out.corner_uv0, sphere.corner_uv0);
}

TEST(TangentsOp, FlatGridTangentsRunAlongTheUAxis) {
  // make_grid maps u along X: every tangent lies along X in the grid's plane.
  const Mesh out = kiln::test::run_mesh_op("mesh.tangents", kiln::make_grid({2, 2}, {3, 3}), {});
  ASSERT_EQ(out.corner_tangent.size(), out.corner_count());
  for (const glm::vec4& t : out.corner_tangent) {
    EXPECT_NEAR(std::abs(t.x), 1.0f, 1e-5f);
    EXPECT_NEAR(t.y, 0.0f, 1e-5f);
    EXPECT_EQ(std::abs(t.w), 1.0f);
  }
}

TEST(TangentsOp, MissingNormalsOrUvsAreErrorsNamingTheInputAndTheFix) {
  Mesh no_normals = kiln::make_cube({1, 1, 1}, glm::ivec3(1));
  no_normals.corner_normal.clear();
  const std::string n = tangents_error(no_normals);
  EXPECT_NE(n.find("input 'in' has no normals"), std::string::npos) << n;
  EXPECT_NE(n.find("mesh.normals"), std::string::npos) << n;

  Mesh no_uvs = kiln::make_cube({1, 1, 1}, glm::ivec3(1));
  no_uvs.corner_uv0.clear();
  const std::string u = tangents_error(no_uvs);
  EXPECT_NE(u.find("input 'in' has no UVs"), std::string::npos) << u;
  EXPECT_NE(u.find("mesh.uvproject"), std::string::npos) << u;
}

TEST(TangentsOp, EmptyMeshStaysEmpty) {
  const Mesh out = kiln::test::run_mesh_op("mesh.tangents", Mesh{}, {});
  EXPECT_EQ(out.corner_count(), 0u);
  EXPECT_TRUE(out.corner_tangent.empty());
}

}  // namespace
