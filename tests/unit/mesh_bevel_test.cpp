#include "baker/mesh/bevel.h"

#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "baker/mesh/adjacency.h"
#include "baker/mesh/face_geometry.h"
#include "baker/mesh/primitives.h"
#include "baker/mesh/select.h"
#include "baker/mesh/validate.h"
#include "baker/mesh/walker.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "support/mesh_fixtures.h"

namespace {

using kiln::Mesh;
using kiln::test::count_faces_of_size;
using kiln::test::is_closed_manifold;

Mesh bevel(const Mesh& in, const nlohmann::json& overrides) {
  return kiln::test::run_mesh_op("mesh.bevel", in, overrides);
}

Mesh unit_cube(int segments = 1) {
  return kiln::make_cube(glm::vec3(1.0f), glm::ivec3(segments));
}

// The cube with its top side (normal +Y) selected.
Mesh cube_with_top_selected() {
  Mesh m = unit_cube();
  kiln::apply_selection(m, kiln::SelectTarget::faces,
                        kiln::faces_by_normal(m, glm::vec3(0, 1, 0), 1.0f),
                        kiln::SelectCombine::replace);
  return m;
}

// The parameter the op's error names, or "no error".
std::string error_param(const Mesh& in, const nlohmann::json& overrides) {
  try {
    bevel(in, overrides);
  } catch (const kiln::OpError& e) {
    return e.param();
  }
  return "no error";
}

TEST(MeshBevel, ChamferingEveryCubeEdgeMakesSixShrunkenQuadsTwelveStripsEightCorners) {
  const Mesh out = bevel(unit_cube(), {{"width", 0.1}});
  EXPECT_EQ(out.face_count(), 26u);
  EXPECT_EQ(out.vertex_count(), 24u);
  EXPECT_EQ(count_faces_of_size(out, 4), 18u);
  EXPECT_EQ(count_faces_of_size(out, 3), 8u);
  EXPECT_TRUE(is_closed_manifold(out));
  EXPECT_EQ(kiln::validate_mesh(out).euler_characteristic(), 2);
  kiln::test::expect_faces_outward(out);
  // Only the new faces are selected.
  for (size_t f = 0; f < out.face_count(); ++f) EXPECT_EQ(out.face_selected[f], f >= 6) << f;
}

TEST(MeshBevel, OriginalFacesKeepTheirPlanesShrunkByTheWidth) {
  const Mesh cube = unit_cube();
  const Mesh out = bevel(cube, {{"width", 0.1}});
  for (size_t f = 0; f < 6; ++f) {
    const glm::vec3 n = kiln::face_normal(cube, f);
    EXPECT_EQ(kiln::face_normal(out, f), n) << f;
    for (uint32_t c = out.face_begin[f]; c < out.face_begin[f + 1]; ++c) {
      const glm::vec3 p = out.positions[out.corner_vertex[c]];
      EXPECT_NEAR(glm::dot(p, n), 0.5f, 1e-6f) << "face " << f;
      // Both in-plane coordinates moved 0.1 in from the cube's edges.
      const glm::vec3 in_plane = p - glm::dot(p, n) * n;
      EXPECT_NEAR(std::abs(in_plane.x) + std::abs(in_plane.y) + std::abs(in_plane.z), 0.8f, 1e-6f);
    }
  }
}

TEST(MeshBevel, WidthZeroIsIdentity) {
  const Mesh cube = unit_cube(2);
  const Mesh out = bevel(cube, {{"width", 0.0}, {"segments", 3}});
  EXPECT_EQ(out.positions, cube.positions);
  EXPECT_EQ(out.face_begin, cube.face_begin);
  EXPECT_EQ(out.corner_vertex, cube.corner_vertex);
  EXPECT_EQ(out.corner_normal, cube.corner_normal);
  EXPECT_EQ(out.corner_uv0, cube.corner_uv0);
}

TEST(MeshBevel, SegmentsRoundTheCubeOntoARoundedBox) {
  const float w = 0.1f;
  for (uint32_t n : {2u, 3u, 4u}) {
    const Mesh out = bevel(unit_cube(), {{"width", w}, {"segments", n}});
    // Per edge end n - 1 profile points, a centre per corner; each strip n
    // quads, each corner 3n triangles around its centre.
    EXPECT_EQ(out.vertex_count(), 24u + 24u * (n - 1) + 8u) << n;
    EXPECT_EQ(out.face_count(), 6u + 12u * n + 24u * n) << n;
    EXPECT_EQ(count_faces_of_size(out, 3), 24u * n) << n;
    EXPECT_TRUE(is_closed_manifold(out)) << n;
    EXPECT_EQ(kiln::validate_mesh(out).euler_characteristic(), 2) << n;
    kiln::test::expect_faces_outward(out);
    // Every vertex lies on the box shrunk by w, grown by a ball of radius w:
    // flat sides, cylinders along the edges, spheres at the corners.
    const float inner = 0.5f - w;
    for (const glm::vec3& p : out.positions) {
      const glm::vec3 q = glm::clamp(p, glm::vec3(-inner), glm::vec3(inner));
      EXPECT_NEAR(glm::length(p - q), w, 1e-5f) << n << ": " << p.x << " " << p.y << " " << p.z;
    }
  }
}

TEST(MeshBevel, ChamferNormalsStayHardRoundNormalsGoSmooth) {
  const Mesh chamfer = bevel(unit_cube(), {{"width", 0.1}});
  ASSERT_EQ(chamfer.corner_normal.size(), chamfer.corner_count());
  for (size_t f = 0; f < chamfer.face_count(); ++f)
    for (uint32_t c = chamfer.face_begin[f]; c < chamfer.face_begin[f + 1]; ++c)
      EXPECT_NEAR(glm::dot(chamfer.corner_normal[c], kiln::face_normal(chamfer, f)), 1.0f, 1e-5f);
  // Four segments turn 22.5 degrees per face: the new faces share one normal
  // per vertex.
  const Mesh round = bevel(unit_cube(), {{"width", 0.1}, {"segments", 4}});
  const kiln::Adjacency adj = kiln::build_adjacency(round);
  for (size_t f = 6; f < 6 + 12 * 4; ++f)
    for (uint32_t c = round.face_begin[f]; c < round.face_begin[f + 1]; ++c) {
      const uint32_t v = round.corner_vertex[c];
      kiln::for_each_vertex_corner(round, adj, v, [&](uint32_t other) {
        if (adj.corner_face[other] >= 6) {
          EXPECT_EQ(round.corner_normal[other], round.corner_normal[c]);
        }
      });
    }
  kiln::test::expect_unit_normals(round);
}

TEST(MeshBevel, SelectedTopEdgesJoinAtTheCornersWithoutPatches) {
  const Mesh in = cube_with_top_selected();
  for (uint32_t n : {1u, 3u}) {
    const Mesh out = bevel(in, {{"edges", "selected"}, {"width", 0.2}, {"segments", n}});
    // Each top corner splits in two (top face, vertical edge); the bottom stays.
    EXPECT_EQ(out.vertex_count(), 12u + 4u * (n - 1)) << n;
    EXPECT_EQ(out.face_count(), 6u + 4u * n) << n;
    EXPECT_TRUE(is_closed_manifold(out)) << n;
    EXPECT_EQ(kiln::test::count_set(out.face_selected), 4u * n);
    for (size_t v = 0; v < out.vertex_count(); ++v) {
      const glm::vec3 p = out.positions[v];
      EXPECT_LE(p.y, 0.5f);
      if (p.y < -0.49f) {
        EXPECT_NEAR(std::abs(p.x) + std::abs(p.z), 1.0f, 1e-6f);  // untouched
      }
    }
    // The top side stays at y = 0.5, shrunk by the width; the sides' top
    // corners slid down their vertical edges by the width.
    for (size_t f = 0; f < 6; ++f) {
      const glm::vec3 nrm = kiln::face_normal(out, f);
      for (uint32_t c = out.face_begin[f]; c < out.face_begin[f + 1]; ++c) {
        const glm::vec3 p = out.positions[out.corner_vertex[c]];
        if (nrm.y > 0.99f) {
          EXPECT_FLOAT_EQ(p.y, 0.5f);
          EXPECT_NEAR(std::abs(p.x), 0.3f, 1e-6f);
        } else if (p.y > 0.0f) {
          EXPECT_NEAR(p.y, 0.3f, 1e-6f);
        }
      }
    }
  }
}

TEST(MeshBevel, ShrunkenFacesReinterpolateTheirUvs) {
  const Mesh out = bevel(unit_cube(), {{"width", 0.25}});
  ASSERT_EQ(out.corner_uv0.size(), out.corner_count());
  // Each side's UVs spanned [0, 1]; its corners moved a quarter in.
  for (uint32_t c = out.face_begin[0]; c < out.face_begin[6]; ++c) {
    EXPECT_NEAR(std::abs(out.corner_uv0[c].x - 0.5f), 0.25f, 1e-6f) << c;
    EXPECT_NEAR(std::abs(out.corner_uv0[c].y - 0.5f), 0.25f, 1e-6f) << c;
  }
}

TEST(MeshBevel, CreasesOnBevelledEdgesGoOthersFollowTheirEdges) {
  Mesh in = cube_with_top_selected();
  const kiln::Adjacency adj = kiln::build_adjacency(in);
  for (uint32_t e = 0; e < adj.edge_count(); ++e) {
    uint32_t a, b;
    kiln::edge_vertices(in, adj, e, a, b);
    in.creases.push_back({a, b, 5.0f});
  }
  const Mesh out = bevel(in, {{"edges", "selected"}, {"width", 0.2}});
  // 12 edges less the 4 bevelled ones; every listed crease is an edge.
  ASSERT_EQ(out.creases.size(), 8u);
  EXPECT_EQ(kiln::mesh_consistency_error(out), "");
  const std::vector<float> w = kiln::edge_crease_weights(out, kiln::build_adjacency(out));
  size_t listed = 0;
  for (float x : w) listed += x == 5.0f;
  EXPECT_EQ(listed, 8u);
}

TEST(MeshBevel, NothingSelectedOrNoSharpEdgeChangesNothing) {
  const Mesh cube = unit_cube();
  EXPECT_EQ(bevel(cube, {{"edges", "selected"}}).corner_vertex, cube.corner_vertex);
  const Mesh sphere = kiln::make_sphere(1.0f, 32, 16);
  EXPECT_EQ(bevel(sphere, {{"angle", 30}}).positions, sphere.positions);
}

TEST(MeshBevel, TooWideIsAnErrorOnWidth) {
  EXPECT_EQ(error_param(unit_cube(), {{"width", 0.49}}), "no error");
  EXPECT_EQ(error_param(unit_cube(), {{"width", 0.5}}), "width");
  EXPECT_EQ(error_param(unit_cube(), {{"width", 0.8}}), "width");
  // Sliding down a vertical edge past its far end.
  EXPECT_EQ(error_param(cube_with_top_selected(), {{"edges", "selected"}, {"width", 1.5}}),
            "width");
}

TEST(MeshBevel, OpenEdgesAndCrowdedVerticesAreRejected) {
  // A box without its top: bevelling its open rim is refused.
  Mesh open = unit_cube();
  kiln::delete_faces(open, kiln::faces_by_normal(open, glm::vec3(0, 1, 0), 1.0f));
  open.vertex_selected.assign(open.vertex_count(), 1);
  EXPECT_EQ(error_param(open, {{"edges", "selected"}}), "");
  // Two edges from the centre of a side at right angles: one face between
  // them on one side, three on the other.
  Mesh cube = unit_cube(2);
  kiln::apply_selection(
      cube, kiln::SelectTarget::vertices,
      kiln::vertices_in_box(cube, glm::vec3(-0.01f, 0.49f, -0.01f), glm::vec3(0.51f, 0.51f, 0.01f)),
      kiln::SelectCombine::replace);
  std::vector<uint8_t> more =
      kiln::vertices_in_box(cube, glm::vec3(-0.01f, 0.49f, -0.01f), glm::vec3(0.01f, 0.51f, 0.51f));
  kiln::apply_selection(cube, kiln::SelectTarget::vertices, more, kiln::SelectCombine::add);
  ASSERT_EQ(kiln::test::count_set(kiln::selected_vertex_mask(cube)), 3u);
  EXPECT_EQ(error_param(cube, {{"edges", "selected"}}), "edges");
}

TEST(MeshBevel, SegmentedCubeBevelsAlongItsEdgesOnly) {
  // Two segments: 24 edge halves bevelled, flat inner edges untouched; edge
  // midpoints split along their flat edges.
  const Mesh out = bevel(unit_cube(2), {{"width", 0.1}});
  EXPECT_TRUE(is_closed_manifold(out));
  EXPECT_EQ(out.face_count(), 24u + 24u + 8u);
  EXPECT_EQ(kiln::validate_mesh(out).euler_characteristic(), 2);
  kiln::test::expect_faces_outward(out);
}

}  // namespace
