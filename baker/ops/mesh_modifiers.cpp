// Mesh modifiers: mesh.transform and mesh.triangulate.
#include <cmath>
#include <memory>

#include <glm/gtc/matrix_transform.hpp>

#include "baker/mesh/select.h"
#include "baker/mesh/transform.h"
#include "baker/mesh/triangulate.h"
#include "baker/ops/mesh_params.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"

namespace kiln {
namespace {

// The centre of the bounds of the masked vertices (the origin when none is).
glm::vec3 masked_bounds_center(const Mesh& mesh, const std::vector<uint8_t>& mask) {
  glm::vec3 lo(INFINITY), hi(-INFINITY);
  for (size_t v = 0; v < mesh.vertex_count(); ++v) {
    if (!mask[v]) continue;
    lo = glm::min(lo, mesh.positions[v]);
    hi = glm::max(hi, mesh.positions[v]);
  }
  return lo.x <= hi.x ? 0.5f * (lo + hi) : glm::vec3(0.0f);
}

Value run_transform(OpContext& ctx) {
  const glm::mat4 m =
      trs_matrix(ctx.param_vec3("scale"), ctx.param_vec3("rotate"), ctx.param_vec3("translate"));
  // The range cannot exclude zero from the middle; a collapsed axis has no
  // normal transform.
  if (!std::isnormal(glm::determinant(glm::mat3(m))))
    throw OpError("scale", "scale must be non-zero on every axis");
  std::shared_ptr<Mesh> mesh = ctx.take_as<Mesh>(0);
  const std::vector<uint8_t> mask = selection_vertex_mask(ctx, *mesh);
  const glm::vec3 pivot = ctx.param_string("pivot_mode") == "bounds_center"
                              ? masked_bounds_center(*mesh, mask)
                              : ctx.param_vec3("pivot");
  const glm::mat4 id(1.0f);
  const glm::mat4 about = glm::translate(id, pivot) * m * glm::translate(id, -pivot);
  if (only_selected(ctx))
    transform_vertices(*mesh, about, mask);
  else
    transform_mesh(*mesh, about);
  return mesh;
}

OpSpec transform_spec() {
  // 2: tangents, second UVs and colours follow the transform and a mirror's winding flip.
  return mesh_op_spec(
      "mesh.transform", 2,
      "Scales, rotates (X, then Y, then Z) and translates a mesh or its selected vertices about "
      "a pivot; mirroring the whole mesh keeps faces front.",
      {
          ParamSpec::Vector3("scale", glm::vec3(1.0f), -10000.0, 10000.0,
                             "Scale per axis, applied first; negative mirrors, zero is an error."),
          ParamSpec::Vector3("rotate", glm::vec3(0.0f), -360.0, 360.0,
                             "Rotation in degrees about X, then Y, then Z."),
          ParamSpec::Vector3("translate", glm::vec3(0.0f), -100000.0, 100000.0,
                             "Translation, applied last."),
          selection_param("Transform every vertex, or only the selected ones (nothing when none is "
                          "selected; the winding is kept even when mirroring)."),
          ParamSpec::Choice(
              "pivot_mode", {"point", "bounds_center"}, "point",
              "Scale and rotate about `pivot`, or about the centre of the bounds of the "
              "vertices being transformed."),
          ParamSpec::Vector3("pivot", glm::vec3(0.0f), -100000.0, 100000.0,
                             "point: the fixed point of scaling and rotation."),
      },
      run_transform);
}

Value run_triangulate(OpContext& ctx) {
  std::shared_ptr<Mesh> mesh = ctx.take_as<Mesh>(0);
  triangulate_mesh(*mesh);
  return mesh;
}

OpSpec triangulate_spec() {
  return mesh_op_spec(
      "mesh.triangulate", 1,
      "Splits every face of more than three corners into triangles covering the same area (a fan "
      "when convex, ear clipping otherwise), keeping corner attributes, material and selection.",
      {}, run_triangulate);
}

const OpRegistration transform_reg{transform_spec()};
const OpRegistration triangulate_reg{triangulate_spec()};

}  // namespace
}  // namespace kiln
