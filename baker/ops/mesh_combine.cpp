// Combining meshes: mesh.merge, mesh.multiply, mesh.mirror and mesh.center.
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>

#include "baker/mesh/combine.h"
#include "baker/mesh/transform.h"
#include "baker/ops/mesh_params.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"

namespace kiln {
namespace {

// Throws OpError(param) when a result of `faces` faces and `corners` corners
// would exceed the bake's --max-faces or the corner ceiling of 32-bit indices;
// called before anything is allocated.
void check_combined_size(const OpContext& ctx, const char* param, size_t faces, size_t corners) {
  const uint64_t cap = ctx.limits().max_faces;
  if (faces <= cap && corners <= kMaxCombinedCorners) return;
  std::string msg = "the result would have ";
  msg += std::to_string(faces);
  msg += " faces and ";
  msg += std::to_string(corners);
  msg += " corners, over the limit of ";
  if (faces > cap) {
    msg += std::to_string(cap);
    msg += " faces; --max-faces raises it";
  } else {
    msg += std::to_string(kMaxCombinedCorners);
    msg += " corners that 32-bit indices allow";
  }
  throw OpError(param, msg);
}

Value run_merge(OpContext& ctx) {
  const size_t n = ctx.input_count();
  if (n == 0) throw OpError("", "mesh.merge needs at least one input");
  if (n == 1) return ctx.take_as<Mesh>(0);
  std::vector<const Mesh*> meshes;
  size_t faces = 0, corners = 0;
  for (size_t i = 0; i < n; ++i) {
    meshes.push_back(&ctx.input_as<Mesh>(i));
    faces += meshes.back()->face_count();
    corners += meshes.back()->corner_count();
  }
  check_combined_size(ctx, "", faces, corners);
  return std::make_shared<Mesh>(merge_meshes(meshes));
}

OpSpec merge_spec() {
  return mesh_op_spec(
      "mesh.merge", 1,
      "All input meshes in one, in input order; attributes missing from some inputs get defaults "
      "there (face normals, UV 0, white); material slots are kept.",
      {}, run_merge, {InputSpec{"in", ValueType::mesh, true, false}});
}

Value run_multiply(OpContext& ctx) {
  const int copies = ctx.param_int("copies");
  const glm::mat4 step =
      trs_matrix(ctx.param_vec3("scale"), ctx.param_vec3("rotate"), ctx.param_vec3("translate"));
  if (!std::isnormal(glm::determinant(glm::mat3(step))))
    throw OpError("scale", "scale must be non-zero on every axis");
  const Mesh& in = ctx.input_as<Mesh>(0);
  check_combined_size(ctx, "copies", in.face_count() * size_t(copies),
                      in.corner_count() * size_t(copies));
  if (copies == 1) return ctx.take_as<Mesh>(0);
  return std::make_shared<Mesh>(multiply_mesh(in, copies, step));
}

OpSpec multiply_spec() {
  OpSpec s = mesh_op_spec(
      "mesh.multiply", 1,
      "Copies of a mesh merged into one, copy k transformed k times by one step (scale, then "
      "rotate X, Y, Z, then translate); copy 0 is the input.",
      {
          ParamSpec::Integer("copies", 2, 1, 4096, "Number of copies, the input included."),
          ParamSpec::Vector3("scale", glm::vec3(1.0f), -100.0, 100.0,
                             "Scale of one step; negative mirrors, zero is an error."),
          ParamSpec::Vector3("rotate", glm::vec3(0.0f), -360.0, 360.0,
                             "Rotation of one step in degrees about X, then Y, then Z."),
          ParamSpec::Vector3("translate", glm::vec3(1.0f, 0.0f, 0.0f), -100000.0, 100000.0,
                             "Translation of one step, applied last."),
      },
      run_multiply);
  // The copies hold `copies` times the input's attributes.
  s.estimate = [](const nlohmann::json& params, std::span<const uint64_t> input_bytes) {
    return largest_input_estimate(params, input_bytes) * params.at("copies").get<uint64_t>();
  };
  return s;
}

Value run_mirror(OpContext& ctx) {
  const int axis = axis_index(ctx, "axis");
  if (!ctx.param_bool("merge")) {
    std::shared_ptr<Mesh> mesh = ctx.take_as<Mesh>(0);
    mirror_mesh(*mesh, axis);
    return mesh;
  }
  const Mesh& in = ctx.input_as<Mesh>(0);
  check_combined_size(ctx, "merge", 2 * in.face_count(), 2 * in.corner_count());
  Mesh mirrored = in;
  mirror_mesh(mirrored, axis);
  return std::make_shared<Mesh>(merge_meshes({&in, &mirrored}));
}

OpSpec mirror_spec() {
  return mesh_op_spec(
      "mesh.mirror", 1,
      "Mirrors a mesh in the plane through the origin across an axis, faces kept front-facing; "
      "optionally merged after the original (vertices on the plane are not welded).",
      {
          axis_param("axis", "x", "The axis whose coordinate is negated."),
          ParamSpec::Boolean("merge", false, "Keep the original and append the mirrored copy."),
      },
      run_mirror);
}

Value run_center(OpContext& ctx) {
  std::shared_ptr<Mesh> mesh = ctx.take_as<Mesh>(0);
  const CenterMode mode =
      ctx.param_string("mode") == "centroid" ? CenterMode::centroid : CenterMode::bounds;
  center_mesh(*mesh, mode,
              glm::bvec3(ctx.param_bool("x"), ctx.param_bool("y"), ctx.param_bool("z")));
  return mesh;
}

OpSpec center_spec() {
  return mesh_op_spec(
      "mesh.center", 1,
      "Translates a mesh so the centre of its bounds, or its vertex centroid, is at the origin.",
      {
          ParamSpec::Choice(
              "mode", {"bounds", "centroid"}, "bounds",
              "The centre of the axis-aligned bounds, or the mean of the vertex positions."),
          ParamSpec::Boolean("x", true, "Center along X."),
          ParamSpec::Boolean("y", true, "Center along Y."),
          ParamSpec::Boolean("z", true, "Center along Z."),
      },
      run_center);
}

const OpRegistration merge_reg{merge_spec()};
const OpRegistration multiply_reg{multiply_spec()};
const OpRegistration mirror_reg{mirror_spec()};
const OpRegistration center_reg{center_spec()};

}  // namespace
}  // namespace kiln
