#include <cmath>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <variant>
#include <vector>

#include <gtest/gtest.h>

#include "baker/mesh/ambient_occlusion.h"
#include "baker/mesh/primitives.h"
#include "baker/mesh/select.h"
#include "baker/mesh/transform.h"
#include "baker/ops/op_context.h"
#include "support/mesh_fixtures.h"
#include "support/op_harness.h"
#include "support/threads.h"

namespace {

using kiln::AoOptions;
using kiln::Mesh;

Mesh translated(Mesh m, glm::vec3 t) {
  kiln::transform_mesh(m, kiln::trs_matrix({1, 1, 1}, {0, 0, 0}, t));
  return m;
}

// The vertex of `m` nearest to `p`.
size_t nearest_vertex(const Mesh& m, glm::vec3 p) {
  size_t best = 0;
  for (size_t v = 1; v < m.vertex_count(); ++v)
    if (glm::length(m.positions[v] - p) < glm::length(m.positions[best] - p)) best = v;
  return best;
}

AoOptions options(bool streams, float distance = 10.0f) {
  AoOptions o;
  o.rays = 64;
  o.distance = distance;
  o.ray_streams = streams;
  return o;
}

// A 2 x 2 plane at y = 0 and a 1 x 1 plane at y = 0.5 over its x > 0 half.
Mesh floor_plane() {
  return kiln::make_grid({2, 2}, {8, 8});
}
Mesh roof_plane(float height) {
  return translated(kiln::make_grid({1, 1}, {2, 2}), {0.5f, height, 0.0f});
}

TEST(MeshAo, ALonePlaneIsUnoccluded) {
  for (bool streams : {true, false}) {
    const std::vector<float> ao =
        kiln::vertex_ambient_occlusion(floor_plane(), {}, options(streams));
    ASSERT_EQ(ao.size(), floor_plane().vertex_count());
    for (float a : ao) EXPECT_EQ(a, 1.0f) << "streams " << streams;
  }
}

TEST(MeshAo, InsideAClosedBoxIsFullyOccluded) {
  Mesh box = kiln::make_cube({1, 1, 1}, glm::ivec3(3));
  kiln::flip_faces(box, kiln::face_mask_for(box, false));
  for (bool streams : {true, false}) {
    const std::vector<float> ao = kiln::vertex_ambient_occlusion(box, {}, options(streams));
    for (float a : ao) EXPECT_EQ(a, 0.0f) << "streams " << streams;
  }
}

TEST(MeshAo, AnOccluderDarkensTheVerticesUnderIt) {
  const Mesh floor = floor_plane();
  const Mesh roof = roof_plane(0.5f);
  for (bool streams : {true, false}) {
    const std::vector<float> ao = kiln::vertex_ambient_occlusion(floor, {&roof}, options(streams));
    const size_t under = nearest_vertex(floor, {0.5f, 0.0f, 0.0f});
    const size_t outside = nearest_vertex(floor, {-1.0f, 0.0f, 0.0f});
    EXPECT_GT(ao[under], 0.0f);
    EXPECT_LT(ao[under], 1.0f);
    EXPECT_LT(ao[under], ao[outside]);
    for (float a : ao) {
      EXPECT_GE(a, 0.0f);
      EXPECT_LE(a, 1.0f);
    }
  }
}

TEST(MeshAo, OccludersBeyondTheDistanceDoNotCount) {
  const Mesh floor = floor_plane();
  const Mesh roof = roof_plane(5.0f);
  for (bool streams : {true, false}) {
    for (float a : kiln::vertex_ambient_occlusion(floor, {&roof}, options(streams, 1.0f)))
      EXPECT_EQ(a, 1.0f);
    const std::vector<float> far = kiln::vertex_ambient_occlusion(floor, {&roof}, options(streams));
    EXPECT_LT(far[nearest_vertex(floor, {0.5f, 0.0f, 0.0f})], 1.0f);
  }
}

TEST(MeshAo, ResultsDoNotDependOnTheThreadCount) {
  Mesh bumpy = kiln::make_grid({4, 4}, {40, 40});
  for (glm::vec3& p : bumpy.positions) p.y = 0.3f * std::sin(3.0f * p.x) * std::cos(2.0f * p.z);
  const Mesh roof = roof_plane(0.6f);
  // Four threads even on a machine with fewer cores.
  for (bool streams : {true, false}) {
    std::vector<float> one, four;
    kiln::test::on_threads(
        1, [&] { one = kiln::vertex_ambient_occlusion(bumpy, {&roof}, options(streams, 2.0f)); });
    kiln::test::on_threads(kiln::test::kManyThreads, [&] {
      four = kiln::vertex_ambient_occlusion(bumpy, {&roof}, options(streams, 2.0f));
    });
    ASSERT_EQ(one.size(), four.size());
    EXPECT_EQ(std::memcmp(one.data(), four.data(), one.size() * sizeof(float)), 0);
    size_t partly = 0;
    for (float a : one) partly += a > 0.0f && a < 1.0f;
    EXPECT_GT(partly, one.size() / 4);
  }
}

TEST(MeshAo, RayDirectionsAreUnitAndInTheHemisphere) {
  const glm::vec3 n = glm::normalize(glm::vec3(0.3f, -0.8f, 0.5f));
  for (uint32_t v : {0u, 7u, 123456u})
    for (uint32_t k = 0; k < 64; ++k) {
      const glm::vec3 d = kiln::ao_ray_direction(n, v, k, 64);
      EXPECT_NEAR(glm::length(d), 1.0f, 1e-5f);
      EXPECT_GT(glm::dot(d, n), 0.0f);
    }
  // Cosine weighting: the mean of cos(theta) over the set is about 2/3.
  double sum = 0.0;
  for (uint32_t k = 0; k < 1024; ++k) sum += glm::dot(kiln::ao_ray_direction(n, 5, k, 1024), n);
  EXPECT_NEAR(sum / 1024.0, 2.0 / 3.0, 0.01);
}

Mesh run_ao(const Mesh& in, const std::vector<Mesh>& occluders, const nlohmann::json& params) {
  kiln::test::TestInputs inputs;
  inputs.add("in", std::make_shared<Mesh>(in));
  for (const Mesh& o : occluders) inputs.add("occluders", std::make_shared<Mesh>(o));
  return *std::get<std::shared_ptr<Mesh>>(kiln::test::run_op("mesh.ao", params, inputs));
}

TEST(MeshAoOp, WritesTheVertexOcclusionToEveryCornerColour) {
  const Mesh floor = floor_plane();
  const Mesh roof = roof_plane(0.5f);
  const Mesh out = run_ao(floor, {roof}, {{"distance", 10.0}});
  AoOptions o = options(true);
  const std::vector<float> ao = kiln::vertex_ambient_occlusion(floor, {&roof}, o);
  ASSERT_EQ(out.corner_color.size(), out.corner_count());
  for (size_t c = 0; c < out.corner_count(); ++c) {
    const float a = ao[out.corner_vertex[c]];
    EXPECT_EQ(out.corner_color[c], glm::vec4(a, a, a, 1.0f)) << "corner " << c;
  }
  EXPECT_EQ(out.positions, floor.positions);
  // Without occluders the plane is white.
  for (const glm::vec4& c : run_ao(floor, {}, {}).corner_color) EXPECT_EQ(c, glm::vec4(1.0f));
}

TEST(MeshAoOp, AlphaChannelKeepsTheColours) {
  Mesh floor = floor_plane();
  floor.corner_color.assign(floor.corner_count(), glm::vec4(0.8f, 0.2f, 0.1f, 0.5f));
  const Mesh roof = roof_plane(0.5f);
  const Mesh out = run_ao(floor, {roof}, {{"distance", 10.0}, {"channel", "alpha"}});
  const std::vector<float> ao = kiln::vertex_ambient_occlusion(floor, {&roof}, options(true));
  for (size_t c = 0; c < out.corner_count(); ++c)
    EXPECT_EQ(out.corner_color[c], glm::vec4(0.8f, 0.2f, 0.1f, ao[out.corner_vertex[c]]));
  // A mesh without colours gets white ones.
  for (const glm::vec4& c : run_ao(floor_plane(), {}, {{"channel", "alpha"}}).corner_color)
    EXPECT_EQ(c, glm::vec4(1.0f));
}

TEST(MeshAoOp, BadParametersNameTheParameter) {
  const Mesh floor = floor_plane();
  for (const auto& [name, value] : std::vector<std::pair<std::string, nlohmann::json>>{
           {"rays", 0}, {"rays", 5000}, {"distance", 0.0}, {"offset", -1.0}, {"channel", "red"}}) {
    try {
      run_ao(floor, {}, {{name, value}});
      ADD_FAILURE() << name << " = " << value.dump() << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("'" + name + "'"), std::string::npos) << e.what();
    }
  }
  // Too many rays in all: refused before any is cast.
  const Mesh big = kiln::make_grid({1, 1}, {725, 725});
  try {
    run_ao(big, {}, {{"rays", 4096}});
    ADD_FAILURE() << "2^31 rays were accepted";
  } catch (const kiln::OpError& e) {
    EXPECT_EQ(e.param(), "rays");
    EXPECT_NE(std::string(e.what()).find("limit"), std::string::npos) << e.what();
  }
}

}  // namespace
