// Topology ops: mesh.weld, mesh.normals and mesh.tangents.
#include <memory>
#include <string>

#include "baker/mesh/adjacency.h"
#include "baker/mesh/normals.h"
#include "baker/mesh/tangents.h"
#include "baker/mesh/weld.h"
#include "baker/ops/mesh_params.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"

namespace kiln {
namespace {

Value run_weld(OpContext& ctx) {
  std::shared_ptr<Mesh> mesh = ctx.take_as<Mesh>(0);
  weld_by_position(*mesh, ctx.param_float("epsilon"));
  return mesh;
}

OpSpec weld_spec() {
  return mesh_op_spec(
      "mesh.weld", 1,
      "Merges vertices closer than epsilon (0: identical positions) into the lowest-index one; "
      "corner attributes keep their seams, collapsed faces are removed.",
      {
          ParamSpec::Real("epsilon", 0.0, 0.0, 1000.0,
                          "Merge distance; 0 merges only vertices at exactly the same position."),
      },
      run_weld);
}

Value run_normals(OpContext& ctx) {
  std::shared_ptr<Mesh> mesh = ctx.take_as<Mesh>(0);
  if (ctx.param_string("mode") == "flat") {
    mesh->corner_normal = flat_corner_normals(*mesh);
  } else {
    NormalOptions options;
    options.smoothing_angle_degrees = ctx.param_float("angle");
    options.split_creases = ctx.param_bool("creases");
    mesh->corner_normal = smooth_corner_normals(*mesh, build_adjacency(*mesh), options);
  }
  // Tangents are built on the normals; old ones would no longer be orthogonal.
  mesh->corner_tangent.clear();
  return mesh;
}

OpSpec normals_spec() {
  return mesh_op_spec(
      "mesh.normals", 3,
      "Recomputes corner normals: flat, or angle-weighted and smooth across edges below the "
      "smoothing angle; drops tangents.",
      {
          ParamSpec::Choice("mode", {"smooth", "flat"}, "smooth",
                            "flat: each face its own normal; smooth: shared across soft edges."),
          ParamSpec::Real("angle", 30.0, 0.0, 180.0,
                          "Smooth mode: edges whose faces meet at more than this many degrees stay "
                          "hard; 180 smooths every edge."),
          ParamSpec::Boolean("creases", true, "Smooth mode: creased edges (weight > 0) stay hard."),
      },
      run_normals);
}

Value run_tangents(OpContext& ctx) {
  std::shared_ptr<Mesh> mesh = ctx.take_as<Mesh>(0);
  // Checked here rather than left to mikktspace_tangents so the message says
  // which op to add upstream.
  if (mesh->corner_count() > 0 && mesh->corner_normal.empty())
    throw OpError("", "input 'in' has no normals (corner_normal); add mesh.normals before it");
  if (mesh->corner_count() > 0 && mesh->corner_uv0.empty())
    throw OpError("", "input 'in' has no UVs (corner_uv0); add mesh.uvproject before it");
  mesh->corner_tangent = mikktspace_tangents(*mesh);
  return mesh;
}

OpSpec tangents_spec() {
  return mesh_op_spec(
      "mesh.tangents", 2,
      "Computes corner tangents by MikkTSpace from the normals and first UVs, in glTF's frame "
      "(bitangent cross(N, T) * w towards the image's up), so normal maps baked elsewhere shade "
      "correctly; needs both.",
      {}, run_tangents);
}

const OpRegistration weld_reg{weld_spec()};
const OpRegistration normals_reg{normals_spec()};
const OpRegistration tangents_reg{tangents_spec()};

}  // namespace
}  // namespace kiln
