// The material op: glTF metallic-roughness factors plus optional textures.
#include <memory>

#include <fmt/format.h>

#include "baker/material/material.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "baker/texture/lighting.h"

namespace kiln {
namespace {

// The bound texture of declared input `name`, or an empty slot.
MaterialTexture texture_slot(const OpContext& ctx, const char* name) {
  const int i = ctx.input_index(name);
  if (i < 0) return {};
  return {ctx.share_as<Texture>(size_t(i)), ctx.input_hash(size_t(i))};
}

// A mask or blend material whose alpha never leaves the range that draws
// every texel solid looks broken in every viewer (a cut-out fence drawn as
// solid quads, a blended pane with nothing to blend), and one whose alpha
// never reaches a mask's cutoff draws nothing. None of these is an error: a
// base colour may be meant to change later.
void warn_of_alpha_that_cannot_work(OpContext& ctx, const Material& m) {
  const AlphaRange a = base_color_alpha_range(m);
  if (m.alpha_mode == Material::AlphaMode::mask && a.lowest >= m.alpha_cutoff)
    ctx.log(fmt::format("alpha_mode is mask, but the base colour's alpha never drops below "
                        "alpha_cutoff {:.3g} (its lowest is {:.3g}): nothing is cut away and the "
                        "surface renders solid",
                        m.alpha_cutoff, a.lowest),
            "alpha_mode");
  else if (m.alpha_mode == Material::AlphaMode::mask && a.highest < m.alpha_cutoff)
    ctx.log(fmt::format("alpha_mode is mask, but the base colour's alpha never reaches "
                        "alpha_cutoff {:.3g} (its highest is {:.3g}): everything is cut away",
                        m.alpha_cutoff, a.highest),
            "alpha_mode");
  if (m.alpha_mode == Material::AlphaMode::blend && a.lowest >= 1.0f)
    ctx.log(
        "alpha_mode is blend, but the base colour is opaque everywhere (alpha 1): the surface "
        "renders as opaque would, at blending's cost (sorting, no depth writes)",
        "alpha_mode");
}

Value run_material(OpContext& ctx) {
  auto m = std::make_shared<Material>();
  m->name = ctx.op_id();
  // Given sRGB-encoded, as every colour parameter is; glTF's (and the pack's)
  // baseColorFactor is linear, as mesh.color stores vertex colours.
  const glm::vec4 srgb = ctx.param_color("base_color_factor");
  m->base_color_factor = glm::vec4(srgb_to_linear(srgb.r), srgb_to_linear(srgb.g),
                                   srgb_to_linear(srgb.b), srgb.a);
  m->metallic_factor = ctx.param_float("metallic_factor");
  m->roughness_factor = ctx.param_float("roughness_factor");
  m->emissive_factor = ctx.param_vec3("emissive_factor");
  m->normal_scale = ctx.param_float("normal_scale");
  m->occlusion_strength = ctx.param_float("occlusion_strength");
  m->double_sided = ctx.param_bool("double_sided");
  const std::string alpha = ctx.param_string("alpha_mode");
  m->alpha_mode = alpha == "opaque"  ? Material::AlphaMode::opaque
                  : alpha == "mask"  ? Material::AlphaMode::mask
                  : alpha == "blend" ? Material::AlphaMode::blend
                                     : Material::AlphaMode::auto_;
  m->alpha_cutoff = ctx.param_float("alpha_cutoff");
  m->base_color = texture_slot(ctx, "base_color");
  m->metallic_roughness = texture_slot(ctx, "metallic_roughness");
  m->normal = texture_slot(ctx, "normal");
  m->occlusion = texture_slot(ctx, "occlusion");
  m->emissive = texture_slot(ctx, "emissive");
  warn_of_alpha_that_cannot_work(ctx, *m);
  return m;
}

InputSpec optional_texture(const char* name) {
  InputSpec in{name, ValueType::texture};
  in.optional = true;
  return in;
}

OpSpec material_spec() {
  OpSpec s;
  s.name = "material";
  s.version = 3;
  s.doc = "A glTF metallic-roughness material; every texture is optional.";
  s.inputs = {optional_texture("base_color"), optional_texture("metallic_roughness"),
              optional_texture("normal"), optional_texture("occlusion"),
              optional_texture("emissive")};
  s.output = ValueType::material;
  s.params = {
      ParamSpec::Rgba("base_color_factor", glm::vec4(1.0f),
                      "Multiplies the base colour texture; given sRGB-encoded like every colour, "
                      "stored linear as glTF's baseColorFactor (alpha as given)."),
      ParamSpec::Real("metallic_factor", 0.0, 0.0, 1.0, "Metalness; multiplies the texture's B."),
      ParamSpec::Real("roughness_factor", 1.0, 0.0, 1.0, "Roughness; multiplies the texture's G."),
      ParamSpec::Vector3("emissive_factor", glm::vec3(0.0f), 0.0, 1.0,
                         "Emitted colour; multiplies the emissive texture."),
      ParamSpec::Real("normal_scale", 1.0, 0.0, 10.0, "Strength of the normal map's X and Y."),
      ParamSpec::Real("occlusion_strength", 1.0, 0.0, 1.0, "How much the occlusion map applies."),
      ParamSpec::Boolean("double_sided", false, "Render back faces too (no culling)."),
      ParamSpec::Choice("alpha_mode", {"auto", "opaque", "mask", "blend"}, "auto",
                        "glTF alphaMode; auto is blend when the base colour's alpha is ever "
                        "below 1, else opaque."),
      ParamSpec::Real("alpha_cutoff", 0.5, 0.0, 1.0, "Mask mode: alpha below this is cut away."),
  };
  s.run = run_material;
  return s;
}

const OpRegistration material_reg{material_spec()};

}  // namespace
}  // namespace kiln
