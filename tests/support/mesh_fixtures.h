// Shared helpers for mesh tests: running a mesh op, topology checks through
// validate_mesh, counting, and small hand-built meshes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <variant>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "baker/mesh/face_geometry.h"
#include "baker/mesh/mesh.h"
#include "baker/mesh/validate.h"
#include "support/op_harness.h"

namespace kiln::test {

// Runs mesh op `op` on a copy of `in` with its defaults updated by `overrides`.
inline Mesh run_mesh_op(const char* op, const Mesh& in, const nlohmann::json& overrides) {
  TestInputs inputs;
  inputs.add("in", std::make_shared<Mesh>(in));
  return *std::get<std::shared_ptr<Mesh>>(run_op(op, overrides, inputs));
}

// Runs mesh op `op` on copies of every mesh in `in`, all bound to input "in".
inline Mesh run_mesh_op(const char* op, const std::vector<Mesh>& in,
                        const nlohmann::json& overrides) {
  TestInputs inputs;
  for (const Mesh& m : in) inputs.add("in", std::make_shared<Mesh>(m));
  return *std::get<std::shared_ptr<Mesh>>(run_op(op, overrides, inputs));
}

// Consistent, closed, manifold and without degenerate faces (validate_mesh);
// the failure message lists every count.
inline ::testing::AssertionResult is_closed_manifold(const Mesh& m) {
  const std::string err = mesh_consistency_error(m);
  if (!err.empty()) return ::testing::AssertionFailure() << "inconsistent mesh: " << err;
  const MeshValidation v = validate_mesh(m);
  if (!v.closed_manifold()) return ::testing::AssertionFailure() << v.summary();
  return ::testing::AssertionSuccess();
}

// Number of non-zero entries.
inline size_t count_set(const std::vector<uint8_t>& mask) {
  size_t n = 0;
  for (uint8_t x : mask) n += x != 0;
  return n;
}

// Number of faces with exactly `corners` corners.
inline size_t count_faces_of_size(const Mesh& m, uint32_t corners) {
  size_t n = 0;
  for (size_t f = 0; f < m.face_count(); ++f) n += m.face_size(f) == corners;
  return n;
}

// Every face of a mesh convex about `center` is wound counter-clockwise seen
// from outside.
inline void expect_faces_outward(const Mesh& m, glm::dvec3 center = glm::dvec3(0.0)) {
  for (size_t f = 0; f < m.face_count(); ++f)
    EXPECT_GT(glm::dot(face_area_vector(m, f), face_centroid(m, f) - center), 0.0) << "face " << f;
}

// Every corner normal has unit length.
inline void expect_unit_normals(const Mesh& m, float tolerance = 1e-5f) {
  for (const glm::vec3& n : m.corner_normal) EXPECT_NEAR(glm::length(n), 1.0f, tolerance);
}

// A regular tetrahedron with outward faces and no attributes.
inline Mesh tetrahedron() {
  Mesh m;
  m.positions = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  m.add_face({0, 1, 2}, {}, {});
  m.add_face({0, 3, 1}, {}, {});
  m.add_face({0, 2, 3}, {}, {});
  m.add_face({1, 3, 2}, {}, {});
  return m;
}

}  // namespace kiln::test
