#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "baker/mesh/primitives.h"
#include "baker/mesh/ray_scene.h"

namespace {

using kiln::Mesh;
using kiln::RayHit;

glm::vec3 hit_point(const Mesh& m, const RayHit& h) {
  glm::vec3 p(0.0f);
  for (int i = 0; i < 3; ++i) p += h.weights[i] * m.positions[m.corner_vertex[h.corners[i]]];
  return p;
}

TEST(RayScene, FirstHitNamesTheMeshFaceCornersAndWeights) {
  const Mesh grid = kiln::make_grid({2, 2}, {2, 2});
  const Mesh cube = kiln::make_cube({1, 1, 1}, {1, 1, 1});
  const kiln::RayScene scene({&grid, &cube});
  RayHit h;
  // Down onto the cube's top (y = 0.5), which is in front of the grid.
  const glm::vec3 origin(0.2f, 3.0f, 0.1f), down(0, -1, 0);
  ASSERT_TRUE(scene.intersect(origin, down, 0.0f, 10.0f, h));
  EXPECT_EQ(h.mesh, 1u);
  EXPECT_NEAR(h.t, 2.5f, 1e-5f);
  EXPECT_NEAR(h.weights[0] + h.weights[1] + h.weights[2], 1.0f, 1e-6f);
  for (int i = 0; i < 3; ++i) {
    EXPECT_GE(h.weights[i], 0.0f);
    EXPECT_GE(h.corners[i], cube.face_begin[h.face]);
    EXPECT_LT(h.corners[i], cube.face_begin[h.face + 1]);
  }
  const glm::vec3 p = hit_point(cube, h);
  EXPECT_NEAR(glm::length(p - (origin + h.t * down)), 0.0f, 1e-5f);
  // Every corner of the face hit has the top's normal.
  for (int i = 0; i < 3; ++i) EXPECT_GT(cube.corner_normal[h.corners[i]].y, 0.99f);

  // Beside the cube, the grid at y = 0.
  ASSERT_TRUE(scene.intersect({0.9f, 1.0f, 0.9f}, down, 0.0f, 10.0f, h));
  EXPECT_EQ(h.mesh, 0u);
  EXPECT_NEAR(h.t, 1.0f, 1e-5f);
  EXPECT_NEAR(hit_point(grid, h).x, 0.9f, 1e-5f);
  // Out of reach: tfar stops short.
  EXPECT_FALSE(scene.intersect({0.9f, 1.0f, 0.9f}, down, 0.0f, 0.5f, h));
}

TEST(RayScene, StreamsFindTheSameHitsAsSingleRays) {
  const Mesh sphere = kiln::make_sphere(1.0f, 24, 12);
  const kiln::RayScene scene({&sphere});
  std::vector<RTCRayHit> rays;
  for (int k = 0; k < 64; ++k) {
    const float a = float(k) * 0.37f;
    const glm::vec3 dir = glm::normalize(glm::vec3(std::cos(a), std::sin(a * 1.3f), std::sin(a)));
    rays.push_back(
        kiln::intersection_ray(glm::vec3(0.1f, 0.0f, 0.0f), dir, 0.0f, 5.0f, unsigned(k)));
  }
  std::vector<RTCRayHit> stream = rays;
  scene.intersect(stream.data(), stream.size(), true);
  for (size_t k = 0; k < rays.size(); ++k) {
    RayHit single;
    const RTCRay& r = rays[k].ray;
    ASSERT_TRUE(scene.intersect({r.org_x, r.org_y, r.org_z}, {r.dir_x, r.dir_y, r.dir_z}, r.tnear,
                                r.tfar, single));
    ASSERT_NE(stream[k].hit.geomID, RTC_INVALID_GEOMETRY_ID);
    const RayHit s = scene.hit_of(stream[k]);
    EXPECT_EQ(s.face, single.face);
    EXPECT_EQ(s.corners, single.corners);
    EXPECT_FLOAT_EQ(s.t, single.t);
    // From inside a unit sphere every hit is about 1 away from the centre.
    const glm::vec3 p = glm::vec3(0.1f, 0, 0) + s.t * glm::vec3(r.dir_x, r.dir_y, r.dir_z);
    EXPECT_NEAR(glm::length(p), 1.0f, 0.02f);
  }
}

}  // namespace
