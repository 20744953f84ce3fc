// High-to-low map baking: texture.bake.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "baker/mesh/map_bake.h"
#include "baker/mesh/ray_scene.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "baker/ops/texture_params.h"

namespace kiln {
namespace {

// Rays per bake: 2^32 is hours of work on a workstation at the largest
// sizes, far more likely a typo than an intent.
constexpr uint64_t kMaxBakeRays = uint64_t(1) << 32;

Value run_bake(OpContext& ctx) {
  MapBakeOptions o;
  const std::string map = ctx.param_string("map");
  if (!parse_bake_map(map, o.map)) throw OpError("map", "unknown map '" + map + "'");
  o.width = texture_side(ctx, "width");
  o.height = texture_side(ctx, "height");
  o.frontal_distance = ctx.param_float("frontal_distance");
  o.rear_distance = ctx.param_float("rear_distance");
  o.samples = ctx.param_int("samples");
  o.dilation = ctx.param_int("dilation");
  o.rays = ctx.param_int("rays");
  o.ray_distance = ctx.param_float("ray_distance");
  o.offset = ctx.param_float("offset");
  o.height_range = ctx.param_float("height_range");
  if (!(o.frontal_distance + o.rear_distance > 0.0f))
    throw OpError("frontal_distance", "frontal_distance and rear_distance are both 0");
  const uint64_t budget = map_bake_ray_budget(o);
  if (budget > kMaxBakeRays)
    throw OpError("samples",
                  fmt::format("{}x{} texels at {} samples{} could cast {} rays; the "
                              "limit is {}",
                              o.width, o.height, o.samples,
                              budget > uint64_t(o.width) * uint64_t(o.height) * uint64_t(o.samples)
                                  ? fmt::format(" and {} rays each", o.rays)
                                  : "",
                              budget, kMaxBakeRays));

  const Mesh& low = ctx.input_as<Mesh>(size_t(ctx.input_index("low")));
  const size_t high_input = size_t(ctx.input_index("high"));
  const Mesh& high = ctx.input_as<Mesh>(high_input);
  const int cage_input = ctx.input_index("cage");
  const Mesh* cage = cage_input >= 0 ? &ctx.input_as<Mesh>(size_t(cage_input)) : nullptr;

  // Every bake of the same high mesh in one run shares its scene.
  const std::shared_ptr<const RayScene> scene = ctx.derived<RayScene>(high_input, "ray_scene", [&] {
    return std::make_shared<RayScene>(std::vector<const Mesh*>{&high});
  });
  MapBakeStats stats;
  auto tex = std::make_shared<Texture>(bake_map(low, cage, {&high}, *scene, o, &stats));
  if (stats.unreached_texels > 0)
    ctx.log(
        fmt::format("{} of {} covered texels ({:.2f}%) were reached by no ray, the first at "
                    "texel ({}, {}); they hold the neutral value. Raise frontal_distance or "
                    "rear_distance, or give a cage.",
                    stats.unreached_texels, stats.covered_texels,
                    100.0 * double(stats.unreached_texels) / double(stats.covered_texels),
                    stats.first_unreached_x, stats.first_unreached_y));
  if (stats.covered_texels == 0)
    ctx.log(
        "the low mesh's UV0 covers no texel centre or sample point in [0, 1]; the map is "
        "the neutral value everywhere");
  return tex;
}

OpSpec bake_spec() {
  OpSpec s;
  s.name = "texture.bake";
  s.version = 2;
  s.doc =
      "Bakes a map of the high mesh onto the low mesh's UV0 by casting rays (Embree): ambient "
      "occlusion, a tangent-space normal map in glTF's convention (+X right, +Y up in the image, "
      "MikkTSpace frame), height, thickness "
      "or bent normals. Rays start frontal_distance above the low surface (or on the cage) and "
      "run to rear_distance below it; the first high-mesh hit counts.";
  s.inputs = {InputSpec{"low", ValueType::mesh}, InputSpec{"high", ValueType::mesh},
              InputSpec{"cage", ValueType::mesh, false, true}};
  s.output = ValueType::texture;
  s.params = {
      ParamSpec::Choice("map", {"ao", "normal", "height", "thickness", "bent_normal"}, "normal",
                        "normal and bent_normal: RGB = 0.5 + 0.5 * tangent-space vector; ao, "
                        "height, thickness: grey. A = 1."),
      side_spec("width", 512, 1, "Width in texels."),
      side_spec("height", 512, 1, "Height in texels."),
      ParamSpec::Real("frontal_distance", 0.1, 0.0, 1e6,
                      "Rays start this far above the low surface along its normal (no cage)."),
      ParamSpec::Real("rear_distance", 0.1, 0.0, 1e6,
                      "Rays run on this far below the low surface."),
      ParamSpec::Integer("samples", 4, 1, 64,
                         "Points per texel (a stratified set), averaged against aliasing."),
      ParamSpec::Integer("dilation", 16, 0, 256,
                         "Gutter passes: each fills the empty texels bordering the UV islands "
                         "with the mean of their filled neighbours, so mips and filtering do not "
                         "bleed the background into seams."),
      ParamSpec::Integer("rays", 64, 1, 4096,
                         "ao, thickness, bent_normal: cosine-weighted rays per sample."),
      ParamSpec::Real("ray_distance", 1.0, 1e-6, 1e6,
                      "ao, bent_normal: hits farther away do not occlude; thickness: the depth "
                      "that counts as fully thick."),
      ParamSpec::Real("offset", 0.001, 0.0, 1e3,
                      "ao, thickness, bent_normal: ray origins sit this far off the high "
                      "surface, against self-hits."),
      ParamSpec::Real("height_range", 0.0, 0.0, 1e6,
                      "height: the distance above (below) the low surface that maps to 1 (0); 0 "
                      "takes the larger of frontal_distance and rear_distance (the largest cage "
                      "offset with a cage)."),
  };
  s.run = run_bake;
  s.estimate = texture_estimate;
  return s;
}

const OpRegistration bake_reg{bake_spec()};

}  // namespace
}  // namespace kiln
