// Ray-traced bakes onto meshes: mesh.ao.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "baker/mesh/ambient_occlusion.h"
#include "baker/ops/mesh_params.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"

namespace kiln {
namespace {

// Rays per bake, all vertices together: beyond this a bake would run for
// hours on a workstation, far more likely a mistake than an intent.
constexpr uint64_t kMaxAoRays = uint64_t(1) << 31;

Value run_ao(OpContext& ctx) {
  AoOptions o;
  o.rays = ctx.param_int("rays");
  o.distance = ctx.param_float("distance");
  o.offset = ctx.param_float("offset");
  const bool alpha = ctx.param_string("channel") == "alpha";
  const Mesh& in = ctx.input_as<Mesh>(0);
  const uint64_t total = uint64_t(in.vertex_count()) * uint64_t(o.rays);
  if (total > kMaxAoRays)
    throw OpError("rays", std::to_string(in.vertex_count()) + " vertices at " +
                              std::to_string(o.rays) + " rays each would cast " +
                              std::to_string(total) + " rays; the limit is " +
                              std::to_string(kMaxAoRays));
  std::vector<const Mesh*> occluders;
  const int first = ctx.input_index("occluders");
  if (first >= 0)
    for (size_t i = size_t(first); i < ctx.input_count(); ++i)
      occluders.push_back(&ctx.input_as<Mesh>(i));
  const std::vector<float> ao = vertex_ambient_occlusion(in, occluders, o);

  std::shared_ptr<Mesh> mesh = ctx.take_as<Mesh>(0);
  if (mesh->corner_color.empty()) mesh->corner_color.assign(mesh->corner_count(), glm::vec4(1.0f));
  for (size_t c = 0; c < mesh->corner_count(); ++c) {
    const float a = ao[mesh->corner_vertex[c]];
    glm::vec4& col = mesh->corner_color[c];
    col = alpha ? glm::vec4(glm::vec3(col), a) : glm::vec4(a, a, a, 1.0f);
  }
  return mesh;
}

OpSpec ao_spec() {
  return mesh_op_spec(
      "mesh.ao", 1,
      "Per-vertex ambient occlusion by ray casting (Embree), written to every corner of the "
      "vertex as a grey colour or as alpha: 1 where the cosine-weighted hemisphere above the "
      "vertex is open, 0 where every ray hits the mesh or an occluder within the distance.",
      {
          ParamSpec::Integer("rays", 64, 1, 4096,
                             "Rays per vertex, over a fixed low-discrepancy set rotated per "
                             "vertex; the result is the fraction that escapes."),
          ParamSpec::Real("distance", 1.0, 1e-6, 1e6,
                          "Hits farther than this from the ray origin do not occlude."),
          ParamSpec::Real("offset", 0.001, 0.0, 1e3,
                          "Ray origins sit this far above the vertex along its normal, so the "
                          "faces around it cannot hit themselves."),
          ParamSpec::Choice("channel", {"color", "alpha"}, "color",
                            "color: RGB = occlusion, A = 1; alpha: A = occlusion, RGB kept "
                            "(white where the mesh had no colours)."),
      },
      run_ao,
      {InputSpec{"in", ValueType::mesh}, InputSpec{"occluders", ValueType::mesh, true, true}});
}

const OpRegistration ao_reg{ao_spec()};

}  // namespace
}  // namespace kiln
