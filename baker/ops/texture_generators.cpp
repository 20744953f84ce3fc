// Texture generators: texture.flat and texture.perlin.
#include <algorithm>
#include <memory>

#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "baker/ops/texture_params.h"
#include "baker/texture/perlin.h"

namespace kiln {
namespace {

Value run_flat(OpContext& ctx) {
  auto tex = std::make_shared<Texture>(texture_side(ctx, "width"), texture_side(ctx, "height"));
  const glm::vec4 c = ctx.param_color("color");
  const uint16_t px[4] = {to_unorm16(c.r), to_unorm16(c.g), to_unorm16(c.b), to_unorm16(c.a)};
  for (size_t i = 0; i < tex->rgba.size(); i += 4) std::copy(px, px + 4, &tex->rgba[i]);
  return tex;
}

OpSpec flat_spec() {
  OpSpec s;
  s.name = "texture.flat";
  s.version = 1;
  s.doc = "A texture filled with one colour.";
  s.output = ValueType::texture;
  s.params = {
      side_spec("width", 256, 1, "Width in pixels."),
      side_spec("height", 256, 1, "Height in pixels."),
      ParamSpec::Rgba("color", glm::vec4(1.0f), "Fill colour (sRGB-encoded RGBA)."),
  };
  s.run = run_flat;
  s.estimate = texture_estimate;
  return s;
}

PerlinMode perlin_mode(const std::string& name) {
  if (name == "abs") return PerlinMode::abs;
  if (name == "sin") return PerlinMode::sin;
  if (name == "abs_sin") return PerlinMode::abs_sin;
  if (name == "norm") return PerlinMode::norm;
  throw OpError("mode", "unknown mode '" + name + "'");
}

Value run_perlin(OpContext& ctx) {
  PerlinParams p;
  p.width = texture_side(ctx, "width");
  p.height = texture_side(ctx, "height");
  p.frequency = ctx.param_int("frequency");
  p.octaves = ctx.param_int("octaves");
  p.persistence = ctx.param_float("persistence");
  p.seed = uint32_t(ctx.param_int("seed"));
  p.mode = perlin_mode(ctx.param_string("mode"));
  p.amplify = ctx.param_float("amplify");
  p.gamma = ctx.param_float("gamma");
  p.color_a = ctx.param_color("color_a");
  p.color_b = ctx.param_color("color_b");
  return std::make_shared<Texture>(perlin_texture(p));
}

OpSpec perlin_spec() {
  OpSpec s;
  s.name = "texture.perlin";
  s.version = 1;
  s.doc = "Seamlessly tiling fractal gradient noise, mapped between two colours.";
  s.output = ValueType::texture;
  s.params = {
      side_spec("width", 256, 1, "Width in pixels."),
      side_spec("height", 256, 1, "Height in pixels."),
      ParamSpec::Integer("frequency", 4, 1, 256,
                         "Noise cells per side in the first octave (whole, so the texture tiles)."),
      ParamSpec::Integer("octaves", 4, 1, 12, "Noise layers, each of twice the frequency."),
      ParamSpec::Real("persistence", 0.5, 0.0, 1.0,
                      "Amplitude factor from one octave to the next."),
      ParamSpec::Integer("seed", 0, 0, 2147483647, "Selects the random gradients."),
      ParamSpec::Choice(
          "mode", {"norm", "abs", "sin", "abs_sin"}, "norm",
          "Noise to value: norm 0.5+0.5n, abs |n|, sin and abs_sin for banded looks."),
      ParamSpec::Real("amplify", 1.0, 0.0, 16.0, "Contrast: multiplies the noise before the mode."),
      ParamSpec::Real("gamma", 1.0, 0.01, 10.0, "Exponent applied to the value; above 1 darkens."),
      ParamSpec::Rgba("color_a", glm::vec4(0.0f, 0.0f, 0.0f, 1.0f), "Colour at value 0 (sRGB)."),
      ParamSpec::Rgba("color_b", glm::vec4(1.0f), "Colour at value 1 (sRGB)."),
  };
  s.run = run_perlin;
  s.estimate = texture_estimate;
  return s;
}

const OpRegistration flat_reg{flat_spec()};
const OpRegistration perlin_reg{perlin_spec()};

}  // namespace
}  // namespace kiln
