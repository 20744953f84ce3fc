// Mesh primitives: mesh.cube and mesh.sphere.
#include <memory>

#include "baker/mesh/primitives.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"

namespace kiln {
namespace {

Value run_cube(OpContext& ctx) {
  return std::make_shared<Mesh>(make_cube(ctx.param_vec3("size"), ctx.param_int("segments")));
}

OpSpec cube_spec() {
  OpSpec s;
  s.name = "mesh.cube";
  s.version = 1;
  s.doc = "A closed box centred on the origin, flat-shaded, each side UV-mapped to [0, 1].";
  s.output = ValueType::mesh;
  s.params = {
      ParamSpec::Vector3("size", glm::vec3(1.0f), 0.0001, 10000.0, "Edge lengths along X, Y, Z."),
      ParamSpec::Integer("segments", 1, 1, 256, "Quads along each edge."),
  };
  s.run = run_cube;
  return s;
}

Value run_sphere(OpContext& ctx) {
  return std::make_shared<Mesh>(
      make_sphere(ctx.param_float("radius"), ctx.param_int("segments"), ctx.param_int("rings")));
}

OpSpec sphere_spec() {
  OpSpec s;
  s.name = "mesh.sphere";
  s.version = 1;
  s.doc = "A closed UV sphere centred on the origin, poles on Y, smooth normals.";
  s.output = ValueType::mesh;
  s.params = {
      ParamSpec::Real("radius", 0.5, 0.0001, 10000.0, "Radius."),
      ParamSpec::Integer("segments", 32, 3, 1024, "Vertices around each ring."),
      ParamSpec::Integer("rings", 16, 2, 512, "Bands from pole to pole."),
  };
  s.run = run_sphere;
  return s;
}

const OpRegistration cube_reg{cube_spec()};
const OpRegistration sphere_reg{sphere_spec()};

}  // namespace
}  // namespace kiln
