// Corner normals and the mesh.normals op.
#include <cmath>
#include <memory>
#include <variant>

#include <gtest/gtest.h>

#include "baker/mesh/adjacency.h"
#include "baker/mesh/face_geometry.h"
#include "baker/mesh/mesh.h"
#include "baker/mesh/normals.h"
#include "baker/mesh/primitives.h"
#include "support/op_harness.h"
#include "support/threads.h"

namespace {

using kiln::Mesh;
using kiln::NormalOptions;

Mesh cube() {
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                 {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  m.add_face({0, 3, 2, 1}, {}, {});
  m.add_face({4, 5, 6, 7}, {}, {});
  m.add_face({0, 1, 5, 4}, {}, {});
  m.add_face({2, 3, 7, 6}, {}, {});
  m.add_face({1, 2, 6, 5}, {}, {});
  m.add_face({0, 4, 7, 3}, {}, {});
  return m;
}

std::vector<glm::vec3> smooth(const Mesh& m, float angle, bool creases = true) {
  NormalOptions o;
  o.smoothing_angle_degrees = angle;
  o.split_creases = creases;
  return kiln::smooth_corner_normals(m, kiln::build_adjacency(m), o);
}

void expect_near(glm::vec3 a, glm::vec3 b, float tol, const char* what) {
  EXPECT_NEAR(glm::length(a - b), 0.0f, tol)
      << what << ": (" << a.x << ", " << a.y << ", " << a.z << ") vs (" << b.x << ", " << b.y
      << ", " << b.z << ")";
}

TEST(MeshNormals, CubeEdgesAreHardBelowNinetyDegreesAndSoftAt180) {
  const Mesh m = cube();
  const std::vector<glm::vec3> hard = smooth(m, 30.0f);
  for (size_t f = 0; f < m.face_count(); ++f)
    for (uint32_t c = m.face_begin[f]; c < m.face_begin[f + 1]; ++c)
      expect_near(hard[c], kiln::face_normal(m, f), 1e-6f, "hard");
  const std::vector<glm::vec3> soft = smooth(m, 180.0f);
  for (uint32_t c = 0; c < m.corner_count(); ++c) {
    // Three faces meet at 90 degrees each: the diagonal away from the centre.
    const glm::vec3 p = m.positions[m.corner_vertex[c]];
    expect_near(soft[c], glm::normalize(p - glm::vec3(0.5f)), 1e-6f, "soft");
  }
  // 90 degrees exactly is still smooth ("at most").
  expect_near(smooth(m, 90.0f)[0], glm::normalize(glm::vec3(-1.0f)), 1e-6f, "at 90");
}

TEST(MeshNormals, AllCornersOfASmoothFanAreBitIdentical) {
  const Mesh m = kiln::make_sphere(1.0f, 17, 9);
  const std::vector<glm::vec3> n = smooth(m, 180.0f);
  std::vector<glm::vec3> first(m.vertex_count(), glm::vec3(NAN));
  for (uint32_t c = 0; c < m.corner_count(); ++c) {
    glm::vec3& f = first[m.corner_vertex[c]];
    if (std::isnan(f.x))
      f = n[c];
    else
      EXPECT_EQ(n[c], f) << "corner " << c;
    // And close to the analytic normal.
    expect_near(n[c], glm::normalize(m.positions[m.corner_vertex[c]]), 0.02f, "sphere");
  }
}

// Angle weighting: splitting a face of a fan into two does not move the normal.
TEST(MeshNormals, AngleWeightingIgnoresHowAFanIsTriangulated) {
  Mesh a;
  a.positions = {{0, 0, 1}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}, {0.5f, 0.5f, 0}};
  // An asymmetric fan around the apex 0: pull vertex 1 outwards.
  a.positions[1] = {2.0f, 0.0f, 0.3f};
  a.add_face({0, 1, 2}, {}, {});
  a.add_face({0, 2, 3}, {}, {});
  a.add_face({0, 3, 4}, {}, {});
  a.add_face({0, 4, 1}, {}, {});
  Mesh b = a;
  b.positions[5] = (b.positions[1] + b.positions[2]) * 0.5f;  // on edge 1-2
  b.face_begin.resize(1);
  b.corner_vertex.clear();
  b.face_material.clear();
  b.add_face({0, 1, 5}, {}, {});
  b.add_face({0, 5, 2}, {}, {});
  b.add_face({0, 2, 3}, {}, {});
  b.add_face({0, 3, 4}, {}, {});
  b.add_face({0, 4, 1}, {}, {});
  const glm::vec3 na = smooth(a, 180.0f)[0], nb = smooth(b, 180.0f)[0];
  expect_near(na, nb, 1e-6f, "apex");
  // An unweighted mean of the face normals would differ: the test can tell.
  glm::dvec3 unit_sum_b(0.0);
  for (size_t f = 0; f < b.face_count(); ++f) unit_sum_b += glm::dvec3(kiln::face_normal(b, f));
  EXPECT_GT(glm::length(glm::normalize(unit_sum_b) - glm::dvec3(nb)), 1e-3);
}

TEST(MeshNormals, CreasedEdgesStayHard) {
  Mesh m = cube();
  // Edges 1-2 (faces 0 and 4) and 1-5 (faces 2 and 4) cut face 4 out of the
  // fan around vertex 1; faces 0 and 2 stay smooth together.
  m.creases = {{1, 2, 1.0f}, {1, 5, 0.5f}};
  const std::vector<glm::vec3> n = smooth(m, 180.0f);
  const uint32_t c01 = m.face_begin[0] + 3;  // face 0 (0, 3, 2, 1) at vertex 1
  expect_near(n[c01], glm::normalize(glm::vec3(0, -1, -1)), 1e-6f, "face 0 side");
  const uint32_t c41 = m.face_begin[4];  // face 4 (1, 2, 6, 5) at vertex 1
  expect_near(n[c41], glm::vec3(1, 0, 0), 1e-6f, "face 4 side");
  // Vertex 6 touches neither crease: still the full diagonal.
  expect_near(n[m.face_begin[4] + 2], glm::normalize(glm::vec3(1)), 1e-6f, "vertex 6");
  // Without crease splitting, all three share the diagonal.
  expect_near(smooth(m, 180.0f, false)[c01], glm::normalize(glm::vec3(1, -1, -1)), 1e-6f, "off");
}

TEST(MeshNormals, OpenGridIsFlatAndBoundaryFansWork) {
  Mesh m;
  for (int j = 0; j <= 3; ++j)
    for (int i = 0; i <= 3; ++i) m.positions.push_back({float(i), float(j), 0.0f});
  for (uint32_t j = 0; j < 3; ++j)
    for (uint32_t i = 0; i < 3; ++i)
      m.add_face({j * 4 + i, j * 4 + i + 1, j * 4 + i + 5, j * 4 + i + 4}, {}, {});
  for (const glm::vec3& n : smooth(m, 30.0f)) EXPECT_EQ(n, glm::vec3(0, 0, 1));
}

TEST(MeshNormals, IndependentOfThreadCount) {
  Mesh m = kiln::make_sphere(1.0f, 64, 32);
  for (size_t v = 0; v < m.vertex_count(); ++v)
    m.positions[v] *= 1.0f + 0.1f * std::sin(float(v) * 0.7f);
  const std::vector<glm::vec3> many =
      kiln::test::on_threads(kiln::test::kManyThreads, [&] { return smooth(m, 40.0f); });
  const std::vector<glm::vec3> one = kiln::test::on_threads(1, [&] { return smooth(m, 40.0f); });
  EXPECT_EQ(one, many);
}

// Two fans meet only at vertex 0 (a bowtie): the vertex walk reaches one of
// them, the other is summed corner by corner; each keeps its own normal.
TEST(MeshNormals, EachFanOfANonManifoldVertexGetsItsOwnNormal) {
  Mesh m;
  const float t = 0.2f;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {0, -1, t}, {-1, -1, 0}, {-1, 0, t}};
  m.add_face({0, 1, 2}, {}, {});  // fan A, flat, +Z
  m.add_face({0, 2, 3}, {}, {});
  m.add_face({0, 4, 5}, {}, {});  // fan B, bent ~32 degrees along 0-5, mirror images
  m.add_face({0, 5, 6}, {}, {});
  const std::vector<glm::vec3> n = smooth(m, 60.0f);
  for (uint32_t f : {0u, 1u}) expect_near(n[m.face_begin[f]], glm::vec3(0, 0, 1), 1e-6f, "fan A");
  // Mirror images: the angle-weighted mean is straight down, which neither
  // face normal is.
  for (uint32_t f : {2u, 3u}) {
    expect_near(n[m.face_begin[f]], glm::vec3(0, 0, -1), 1e-6f, "fan B");
    EXPECT_GT(glm::length(n[m.face_begin[f]] - kiln::face_normal(m, f)), 0.1f);
  }
  EXPECT_EQ(n[m.face_begin[2]], n[m.face_begin[3]]);
}

// A fan longer than the vertex walk's stack arrays takes the per-corner path;
// its corners still agree bit for bit and give the symmetric apex normal.
TEST(MeshNormals, LongFansAreSummedLikeShortOnes) {
  Mesh m;
  const uint32_t k = 100;
  m.positions.push_back({0, 0, 1});
  for (uint32_t i = 0; i < k; ++i) {
    const float a = float(i) * 2.0f * 3.14159265f / float(k);
    m.positions.push_back({std::cos(a), std::sin(a), 0.0f});
  }
  for (uint32_t i = 0; i < k; ++i) m.add_face({0, 1 + i, 1 + (i + 1) % k}, {}, {});
  const std::vector<glm::vec3> n = smooth(m, 180.0f);
  for (uint32_t f = 0; f < k; ++f) ASSERT_EQ(n[m.face_begin[f]], n[0]) << "face " << f;
  expect_near(n[0], glm::vec3(0, 0, 1), 1e-5f, "apex");
}

TEST(MeshNormals, WritingIntoAUsedBufferEqualsAFreshResult) {
  Mesh m = kiln::make_sphere(1.0f, 24, 12);
  const kiln::Adjacency adj = kiln::build_adjacency(m);
  NormalOptions o;
  o.smoothing_angle_degrees = 40.0f;
  std::vector<glm::vec3> out(7, glm::vec3(5.0f));
  kiln::smooth_corner_normals(m, adj, o, out);
  EXPECT_EQ(out, kiln::smooth_corner_normals(m, adj, o));
  std::fill(out.begin(), out.end(), glm::vec3(-3.0f));
  kiln::smooth_corner_normals(m, adj, o, out);
  EXPECT_EQ(out, kiln::smooth_corner_normals(m, adj, o));
}

TEST(MeshNormals, OpFlatAndSmoothModes) {
  auto run = [](const nlohmann::json& params) {
    kiln::test::TestInputs in;
    Mesh m = cube();
    m.corner_tangent.assign(m.corner_count(), glm::vec4(1, 0, 0, 1));
    in.add("in", std::make_shared<Mesh>(m));
    return std::get<std::shared_ptr<Mesh>>(kiln::test::run_op("mesh.normals", params, in));
  };
  const auto flat = run({{"mode", "flat"}});
  ASSERT_EQ(flat->corner_normal.size(), flat->corner_count());
  EXPECT_EQ(flat->corner_normal[0], glm::vec3(0, 0, -1));
  EXPECT_TRUE(flat->corner_tangent.empty());
  const auto soft = run({{"angle", 180.0}});
  expect_near(soft->corner_normal[0], glm::normalize(glm::vec3(-1.0f)), 1e-6f, "op soft");
  const auto hard = run(nlohmann::json::object());  // default 30 degrees
  EXPECT_EQ(hard->corner_normal[0], glm::vec3(0, 0, -1));
}

}  // namespace
