// Colour adjustments: texture.color, texture.hscb and texture.levels.
#include <memory>
#include <string>

#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "baker/texture/color_ops.h"

namespace kiln {
namespace {

ColorMode color_mode(const std::string& name) {
  if (name == "mul") return ColorMode::mul;
  if (name == "add") return ColorMode::add;
  if (name == "sub") return ColorMode::sub;
  if (name == "gray") return ColorMode::gray;
  if (name == "invert") return ColorMode::invert;
  if (name == "scale") return ColorMode::scale;
  throw OpError("mode", "unknown mode '" + name + "'");
}

Value run_color(OpContext& ctx) {
  const ColorMode mode = color_mode(ctx.param_string("mode"));
  std::shared_ptr<Texture> tex = ctx.take_as<Texture>(0);
  color_texture(*tex, mode, ctx.param_color("color"), ctx.param_float("amount"));
  return tex;
}

OpSpec color_spec() {
  OpSpec s;
  s.name = "texture.color";
  s.version = 1;
  s.doc = "Colour arithmetic on the stored values: multiply, add, subtract, grey, invert, scale.";
  s.inputs = {InputSpec{"in", ValueType::texture}};
  s.output = ValueType::texture;
  s.params = {
      ParamSpec::Choice("mode", {"mul", "add", "sub", "gray", "invert", "scale"}, "mul",
                        "mul RGBA by color; add/sub color's RGB; gray Rec.709 luma of the stored "
                        "RGB; invert 1-RGB; scale RGB by amount. Only mul touches alpha."),
      ParamSpec::Rgba("color", glm::vec4(1.0f), "Operand of mul, add and sub (sRGB-encoded RGBA)."),
      ParamSpec::Real("amount", 1.0, 0.0, 16.0, "Factor on RGB in scale mode; results clamp at 1."),
  };
  s.run = run_color;
  return s;
}

Value run_hscb(OpContext& ctx) {
  HscbParams p;
  p.hue = ctx.param_float("hue");
  p.saturation = ctx.param_float("saturation");
  p.contrast = ctx.param_float("contrast");
  p.brightness = ctx.param_float("brightness");
  std::shared_ptr<Texture> tex = ctx.take_as<Texture>(0);
  hscb_texture(*tex, p);
  return tex;
}

OpSpec hscb_spec() {
  OpSpec s;
  s.name = "texture.hscb";
  s.version = 1;
  s.doc = "Hue, saturation (in HSV), contrast and brightness on the stored values; alpha kept.";
  s.inputs = {InputSpec{"in", ValueType::texture}};
  s.output = ValueType::texture;
  s.params = {
      ParamSpec::Real("hue", 0.0, -180.0, 180.0, "Degrees added to the HSV hue."),
      ParamSpec::Real("saturation", 1.0, 0.0, 4.0, "Factor on the HSV saturation; 0 is grey."),
      ParamSpec::Real("contrast", 1.0, 0.0, 4.0, "Factor on RGB around 0.5, after the HSV step."),
      ParamSpec::Real("brightness", 0.0, -1.0, 1.0, "Added to RGB after the contrast."),
  };
  s.run = run_hscb;
  return s;
}

Value run_levels(OpContext& ctx) {
  LevelsParams p;
  p.in_black = ctx.param_float("in_black");
  p.in_white = ctx.param_float("in_white");
  p.gamma = ctx.param_float("gamma");
  p.out_black = ctx.param_float("out_black");
  p.out_white = ctx.param_float("out_white");
  if (!(p.in_white > p.in_black))
    throw OpError("in_white", "in_white must be greater than in_black");
  std::shared_ptr<Texture> tex = ctx.take_as<Texture>(0);
  levels_texture(*tex, p);
  return tex;
}

OpSpec levels_spec() {
  OpSpec s;
  s.name = "texture.levels";
  s.version = 1;
  s.doc = "Levels on RGB: input black and white points, midtone gamma, output range; alpha kept.";
  s.inputs = {InputSpec{"in", ValueType::texture}};
  s.output = ValueType::texture;
  s.params = {
      ParamSpec::Real("in_black", 0.0, 0.0, 1.0, "Input value that becomes out_black."),
      ParamSpec::Real("in_white", 1.0, 0.0, 1.0,
                      "Input value that becomes out_white (> in_black)."),
      ParamSpec::Real("gamma", 1.0, 0.01, 10.0, "Midtone exponent 1/gamma: above 1 brightens."),
      ParamSpec::Real("out_black", 0.0, 0.0, 1.0, "Output value for in_black and below."),
      ParamSpec::Real("out_white", 1.0, 0.0, 1.0,
                      "Output value for in_white and above (may be below out_black)."),
  };
  s.run = run_levels;
  return s;
}

const OpRegistration color_reg{color_spec()};
const OpRegistration hscb_reg{hscb_spec()};
const OpRegistration levels_reg{levels_spec()};

}  // namespace
}  // namespace kiln
