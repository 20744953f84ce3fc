#include "baker/mesh/smooth.h"

#include <cmath>
#include <memory>
#include <variant>

#include <gtest/gtest.h>

#include "baker/mesh/adjacency.h"
#include "baker/mesh/normals.h"
#include "baker/mesh/primitives.h"
#include "baker/mesh/select.h"
#include "baker/mesh/transform.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "support/op_harness.h"
#include "support/threads.h"

namespace {

using kiln::Mesh;

std::shared_ptr<Mesh> run_smooth(const Mesh& in, const nlohmann::json& overrides) {
  kiln::test::TestInputs inputs;
  inputs.add("in", std::make_shared<Mesh>(in));
  return std::get<std::shared_ptr<Mesh>>(kiln::test::run_op("mesh.smooth", overrides, inputs));
}

double mean_radius(const Mesh& m) {
  double sum = 0.0;
  for (const glm::vec3& p : m.positions) sum += glm::length(p);
  return sum / double(m.positions.size());
}

// A tilted grid whose interior vertices are jittered within its plane.
Mesh jittered_tilted_grid() {
  Mesh g = kiln::make_grid(glm::vec2(2.0f), glm::ivec2(16));
  uint32_t state = 12345u;
  auto rnd = [&] {
    state = state * 1664525u + 1013904223u;
    return float(state >> 8) / float(1u << 24) - 0.5f;
  };
  for (glm::vec3& p : g.positions)
    if (std::abs(p.x) < 0.99f && std::abs(p.z) < 0.99f) p += glm::vec3(rnd(), 0.0f, rnd()) * 0.1f;
  kiln::transform_mesh(
      g, kiln::trs_matrix(glm::vec3(1.0f), glm::vec3(30, 20, 10), glm::vec3(1, 2, 3)));
  return g;
}

TEST(MeshSmooth, PlaneStaysPlanarAndBoundaryStaysPut) {
  const Mesh in = jittered_tilted_grid();
  const glm::vec3 n = in.corner_normal[0];
  const float d = glm::dot(n, in.positions[0]);
  for (const char* method : {"laplacian", "taubin"}) {
    const auto out = run_smooth(in, {{"method", method}, {"iterations", 20}});
    double moved = 0.0;
    for (size_t v = 0; v < in.vertex_count(); ++v) {
      EXPECT_NEAR(glm::dot(n, out->positions[v]), d, 1e-4f) << method << " vertex " << v;
      moved += glm::length(out->positions[v] - in.positions[v]);
    }
    EXPECT_GT(moved, 0.1) << method;
    // The grid's outline is its boundary: fixed by default.
    const glm::vec3 corner = in.positions[0];
    EXPECT_EQ(out->positions[0], corner);
    for (const glm::vec3& cn : out->corner_normal) EXPECT_NEAR(glm::dot(cn, n), 1.0f, 1e-4f);
  }
}

TEST(MeshSmooth, SmoothingEvensOutTheJitter) {
  const Mesh in = jittered_tilted_grid();
  // Each interior vertex ends closer to its neighbours' mean: measure the
  // spread of edge lengths.
  auto edge_spread = [](const Mesh& m) {
    double sum = 0, sum2 = 0;
    int n = 0;
    for (size_t f = 0; f < m.face_count(); ++f)
      for (uint32_t i = 0; i < 4; ++i) {
        const double l = glm::length(m.positions[m.corner_vertex[m.face_begin[f] + i]] -
                                     m.positions[m.corner_vertex[m.face_begin[f] + (i + 1) % 4]]);
        sum += l;
        sum2 += l * l;
        ++n;
      }
    return std::sqrt(sum2 / n - (sum / n) * (sum / n));
  };
  EXPECT_LT(edge_spread(*run_smooth(in, {{"iterations", 20}})), 0.5 * edge_spread(in));
}

TEST(MeshSmooth, TaubinShrinksASphereMuchLessThanLaplacian) {
  const Mesh sphere = kiln::make_sphere(1.0f, 32, 16);
  const double r0 = mean_radius(sphere);
  const double lap =
      mean_radius(*run_smooth(sphere, {{"method", "laplacian"}, {"iterations", 20}}));
  const double tau = mean_radius(*run_smooth(sphere, {{"method", "taubin"}, {"iterations", 20}}));
  EXPECT_LT(lap, r0 - 0.02);
  EXPECT_LT(std::abs(r0 - tau), 0.2 * (r0 - lap));
}

TEST(MeshSmooth, IterationsZeroIsIdentity) {
  const Mesh sphere = kiln::make_sphere(1.0f, 16, 8);
  const auto out = run_smooth(sphere, {{"iterations", 0}});
  EXPECT_EQ(out->positions, sphere.positions);
  EXPECT_EQ(out->corner_normal, sphere.corner_normal);
}

TEST(MeshSmooth, OnlySelectedVerticesMove) {
  Mesh sphere = kiln::make_sphere(1.0f, 16, 8);
  kiln::apply_selection(sphere, kiln::SelectTarget::vertices,
                        kiln::vertices_in_box(sphere, glm::vec3(-2, 0.1f, -2), glm::vec3(2)),
                        kiln::SelectCombine::replace);
  const auto out = run_smooth(sphere, {{"selection", "selected"}, {"method", "laplacian"}});
  int moved = 0;
  for (size_t v = 0; v < sphere.vertex_count(); ++v) {
    if (sphere.positions[v].y < 0.1f) {
      EXPECT_EQ(out->positions[v], sphere.positions[v]);
    }
    moved += out->positions[v] != sphere.positions[v];
  }
  EXPECT_GT(moved, 0);
  Mesh none = kiln::make_sphere(1.0f, 16, 8);
  EXPECT_EQ(run_smooth(none, {{"selection", "selected"}})->positions, none.positions);
}

TEST(MeshSmooth, SlidingBoundaryMovesAlongTheBoundaryOnly) {
  // A vertex in the middle of the grid's x = +1 side, pushed along that side:
  // sliding pulls it back along the side (its boundary neighbours), not into
  // the grid; fixed leaves it.
  Mesh grid = kiln::make_grid(glm::vec2(2.0f), glm::ivec2(8));
  size_t mid = grid.vertex_count();
  for (size_t v = 0; v < grid.vertex_count(); ++v)
    if (std::abs(grid.positions[v].x - 1.0f) < 1e-6f && std::abs(grid.positions[v].z) < 1e-6f)
      mid = v;
  ASSERT_LT(mid, grid.vertex_count());
  grid.positions[mid].z = 0.1f;
  const auto slid =
      run_smooth(grid, {{"boundary", "slide"}, {"method", "laplacian"}, {"iterations", 1}});
  EXPECT_FLOAT_EQ(slid->positions[mid].x, 1.0f);
  EXPECT_NEAR(slid->positions[mid].z, 0.05f, 1e-6f);
  const auto fixed =
      run_smooth(grid, {{"boundary", "fixed"}, {"method", "laplacian"}, {"iterations", 1}});
  EXPECT_EQ(fixed->positions[mid], grid.positions[mid]);
}

TEST(MeshSmooth, NormalsAreTheCoreSmoothNormalsAcrossEveryEdge) {
  // A cube has 90 degree edges: normals smooth across all of them, so each
  // vertex gets one normal, the angle-weighted mean of its three sides.
  const Mesh cube = kiln::make_cube(glm::vec3(1.0f), glm::ivec3(1));
  const auto out = run_smooth(cube, {{"iterations", 1}, {"method", "laplacian"}});
  kiln::NormalOptions o;
  o.smoothing_angle_degrees = 180.0f;
  o.split_creases = false;
  EXPECT_EQ(out->corner_normal, kiln::smooth_corner_normals(*out, kiln::build_adjacency(*out), o));
  for (uint32_t c = 0; c < out->corner_count(); ++c) {
    const glm::vec3 dir = glm::normalize(out->positions[out->corner_vertex[c]]);
    EXPECT_NEAR(glm::dot(out->corner_normal[c], dir), 1.0f, 1e-5f) << c;
  }
}

TEST(MeshSmooth, SameOutputOnOneThreadAsOnMany) {
  const Mesh sphere = kiln::make_sphere(1.0f, 128, 64);
  const auto a = kiln::test::on_threads(kiln::test::kManyThreads, [&] {
    return run_smooth(sphere, {{"iterations", 5}});
  });
  const auto b = kiln::test::on_threads(1, [&] { return run_smooth(sphere, {{"iterations", 5}}); });
  EXPECT_EQ(a->positions, b->positions);
  EXPECT_EQ(a->corner_normal, b->corner_normal);
}

}  // namespace
