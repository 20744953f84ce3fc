// Mesh modifiers: mesh.transform.
#include <cmath>
#include <memory>

#include "baker/mesh/transform.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"

namespace kiln {
namespace {

Value run_transform(OpContext& ctx) {
  const glm::mat4 m =
      trs_matrix(ctx.param_vec3("scale"), ctx.param_vec3("rotate"), ctx.param_vec3("translate"));
  // The range cannot exclude zero from the middle; a collapsed axis has no
  // normal transform.
  if (!std::isnormal(glm::determinant(glm::mat3(m))))
    throw OpError("scale", "scale must be non-zero on every axis");
  std::shared_ptr<Mesh> mesh = ctx.take_as<Mesh>(0);
  transform_mesh(*mesh, m);
  return mesh;
}

OpSpec transform_spec() {
  OpSpec s;
  s.name = "mesh.transform";
  s.version = 1;
  s.doc = "Scales, rotates (X, then Y, then Z) and translates a mesh; mirroring keeps faces front.";
  s.inputs = {InputSpec{"in", ValueType::mesh}};
  s.output = ValueType::mesh;
  s.params = {
      ParamSpec::Vector3("scale", glm::vec3(1.0f), -10000.0, 10000.0,
                         "Scale per axis, applied first; negative mirrors, zero is an error."),
      ParamSpec::Vector3("rotate", glm::vec3(0.0f), -360.0, 360.0,
                         "Rotation in degrees about X, then Y, then Z."),
      ParamSpec::Vector3("translate", glm::vec3(0.0f), -100000.0, 100000.0,
                         "Translation, applied last."),
  };
  s.run = run_transform;
  return s;
}

const OpRegistration transform_reg{transform_spec()};

}  // namespace
}  // namespace kiln
