// Pattern generators: texture.gradient, texture.cells, texture.dots,
// texture.bricks and texture.glow.
#include <memory>
#include <string>

#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "baker/ops/texture_params.h"
#include "baker/texture/bricks.h"
#include "baker/texture/cells.h"
#include "baker/texture/dots.h"
#include "baker/texture/glow.h"
#include "baker/texture/gradient.h"

namespace kiln {
namespace {

ParamSpec width_param() {
  return side_spec("width", 256, 1, "Width in pixels.");
}
ParamSpec height_param() {
  return side_spec("height", 256, 1, "Height in pixels.");
}
ParamSpec seed_param(const char* doc) {
  return ParamSpec::Integer("seed", 0, 0, 2147483647, doc);
}

GradientMode gradient_mode(const std::string& name) {
  if (name == "linear") return GradientMode::linear;
  if (name == "radial") return GradientMode::radial;
  if (name == "gaussian") return GradientMode::gaussian;
  if (name == "sine") return GradientMode::sine;
  throw OpError("mode", "unknown mode '" + name + "'");
}

Value run_gradient(OpContext& ctx) {
  GradientParams p;
  p.width = texture_side(ctx, "width");
  p.height = texture_side(ctx, "height");
  p.mode = gradient_mode(ctx.param_string("mode"));
  p.angle = ctx.param_float("angle");
  p.repeat = ctx.param_int("repeat");
  p.sigma = ctx.param_float("sigma");
  p.color_a = ctx.param_color("color_a");
  p.color_b = ctx.param_color("color_b");
  return std::make_shared<Texture>(gradient_texture(p));
}

OpSpec gradient_spec() {
  OpSpec s;
  s.name = "texture.gradient";
  s.version = 1;
  s.doc = "A two-colour gradient: linear, radial, a gaussian bell or a tiling sine wave.";
  s.output = ValueType::texture;
  s.params = {
      width_param(),
      height_param(),
      ParamSpec::Choice("mode", {"linear", "radial", "gaussian", "sine"}, "linear",
                        "linear across the texture, radial from the centre, gaussian bell "
                        "around the centre line, sine wave."),
      ParamSpec::Real("angle", 0.0, -360.0, 360.0,
                      "Direction in degrees: 0 left to right, 90 top to bottom (not radial)."),
      ParamSpec::Integer("repeat", 4, 1, 1024,
                         "Sine waves across the texture (snapped per axis so it tiles)."),
      ParamSpec::Real("sigma", 0.15, 0.001, 1.0,
                      "Gaussian width: standard deviation as a fraction of the texture."),
      ParamSpec::Rgba("color_a", glm::vec4(0.0f, 0.0f, 0.0f, 1.0f), "Colour at value 0 (sRGB)."),
      ParamSpec::Rgba("color_b", glm::vec4(1.0f), "Colour at value 1 (sRGB)."),
  };
  s.run = run_gradient;
  s.estimate = texture_estimate;
  return s;
}

CellsMode cells_mode(const std::string& name) {
  if (name == "f1") return CellsMode::f1;
  if (name == "f2") return CellsMode::f2;
  if (name == "f2_f1") return CellsMode::f2_f1;
  if (name == "cell") return CellsMode::cell;
  throw OpError("mode", "unknown mode '" + name + "'");
}

Value run_cells(OpContext& ctx) {
  CellsParams p;
  p.width = texture_side(ctx, "width");
  p.height = texture_side(ctx, "height");
  p.points = ctx.param_int("points");
  p.seed = uint32_t(ctx.param_int("seed"));
  p.min_distance = ctx.param_float("min_distance");
  p.aspect = ctx.param_float("aspect");
  p.mode = cells_mode(ctx.param_string("mode"));
  p.invert = ctx.param_bool("invert");
  p.color_a = ctx.param_color("color_a");
  p.color_b = ctx.param_color("color_b");
  return std::make_shared<Texture>(cells_texture(p));
}

OpSpec cells_spec() {
  OpSpec s;
  s.name = "texture.cells";
  s.version = 1;
  s.doc = "Seamlessly tiling cellular (Worley/Voronoi) noise, mapped between two colours.";
  s.output = ValueType::texture;
  s.params = {
      width_param(),
      height_param(),
      ParamSpec::Integer("points", 32, 1, 65536, "Feature points drawn over the texture."),
      seed_param("Selects the feature points and cell values."),
      ParamSpec::Real("min_distance", 0.0, 0.0, 0.5,
                      "Least distance between points (fraction of the height); points that "
                      "find no room in 30 draws are dropped."),
      ParamSpec::Real("aspect", 1.0, 0.05, 20.0, "Stretches the cells along x by this factor."),
      ParamSpec::Choice("mode", {"f1", "f2", "f2_f1", "cell"}, "f1",
                        "f1 distance to the nearest point, f2 to the second, f2_f1 their "
                        "difference (borders), cell a random value per cell."),
      ParamSpec::Boolean("invert", false, "Uses 1 - value: swaps the inner and outer colours."),
      ParamSpec::Rgba("color_a", glm::vec4(0.0f, 0.0f, 0.0f, 1.0f), "Colour at value 0 (sRGB)."),
      ParamSpec::Rgba("color_b", glm::vec4(1.0f), "Colour at value 1 (sRGB)."),
  };
  s.run = run_cells;
  s.estimate = texture_estimate;
  return s;
}

Value run_dots(OpContext& ctx) {
  DotsParams p;
  p.width = texture_side(ctx, "width");
  p.height = texture_side(ctx, "height");
  p.count = ctx.param_int("count");
  p.seed = uint32_t(ctx.param_int("seed"));
  const glm::vec2 radius = ctx.param_vec2("radius");
  if (radius.x > radius.y)
    throw OpError("radius", "the smallest radius must not exceed the largest");
  p.radius_min = radius.x;
  p.radius_max = radius.y;
  p.softness = ctx.param_float("softness");
  p.background = ctx.param_color("background");
  p.color = ctx.param_color("color");
  return std::make_shared<Texture>(dots_texture(p));
}

OpSpec dots_spec() {
  OpSpec s;
  s.name = "texture.dots";
  s.version = 1;
  s.doc = "Random round dots on a background, tiling seamlessly.";
  s.output = ValueType::texture;
  s.params = {
      width_param(),
      height_param(),
      ParamSpec::Integer("count", 64, 1, 16384, "Number of dots."),
      seed_param("Selects the dot positions and radii."),
      ParamSpec::Vector2("radius", {0.02f, 0.05f}, 0.0005, 0.25,
                         "[smallest, largest] radius as a fraction of the smaller side."),
      ParamSpec::Real("softness", 0.2, 0.0, 1.0,
                      "Fraction of the radius over which a dot fades to the background."),
      ParamSpec::Rgba("background", glm::vec4(0.0f, 0.0f, 0.0f, 1.0f),
                      "Colour between the dots (sRGB)."),
      ParamSpec::Rgba("color", glm::vec4(1.0f), "Colour of the dots (sRGB)."),
  };
  s.run = run_dots;
  s.estimate = texture_estimate;
  return s;
}

Value run_bricks(OpContext& ctx) {
  BricksParams p;
  p.width = texture_side(ctx, "width");
  p.height = texture_side(ctx, "height");
  p.count_x = ctx.param_int("count_x");
  p.count_y = ctx.param_int("count_y");
  p.joint = ctx.param_float("joint");
  p.offset = ctx.param_float("offset");
  if (p.offset != 0.0f && p.offset != 1.0f && p.count_y % 2 != 0)
    throw OpError("count_y", "with a row offset the row count must be even so the texture tiles");
  p.variation = ctx.param_float("variation");
  p.seed = uint32_t(ctx.param_int("seed"));
  p.brick_color = ctx.param_color("brick_color");
  p.joint_color = ctx.param_color("joint_color");
  return std::make_shared<Texture>(bricks_texture(p));
}

OpSpec bricks_spec() {
  OpSpec s;
  s.name = "texture.bricks";
  s.version = 1;
  s.doc = "A running-bond brick wall with mortar joints, tiling seamlessly.";
  s.output = ValueType::texture;
  s.params = {
      width_param(),
      height_param(),
      ParamSpec::Integer("count_x", 4, 1, 256, "Bricks per row across the texture."),
      ParamSpec::Integer("count_y", 8, 1, 256,
                         "Rows down the texture; even unless offset is 0, so it tiles."),
      ParamSpec::Real("joint", 0.1, 0.0, 1.0, "Mortar width as a fraction of the brick height."),
      ParamSpec::Real("offset", 0.5, 0.0, 1.0, "Shift of every other row, in bricks."),
      ParamSpec::Real("variation", 0.1, 0.0, 1.0,
                      "Per-brick brightness spread: RGB scaled by 1 +- this at most."),
      seed_param("Selects the per-brick variation."),
      ParamSpec::Rgba("brick_color", glm::vec4(0.6f, 0.25f, 0.18f, 1.0f),
                      "Brick colour before variation (sRGB)."),
      ParamSpec::Rgba("joint_color", glm::vec4(0.75f, 0.73f, 0.7f, 1.0f), "Mortar colour (sRGB)."),
  };
  s.run = run_bricks;
  s.estimate = texture_estimate;
  return s;
}

GlowShape glow_shape(const std::string& name) {
  if (name == "ellipse") return GlowShape::ellipse;
  if (name == "rect") return GlowShape::rect;
  throw OpError("shape", "unknown shape '" + name + "'");
}

Value run_glow(OpContext& ctx) {
  GlowParams p;
  p.width = texture_side(ctx, "width");
  p.height = texture_side(ctx, "height");
  p.center = ctx.param_vec2("center");
  p.radii = ctx.param_vec2("radii");
  p.power = ctx.param_float("power");
  p.shape = glow_shape(ctx.param_string("shape"));
  p.background = ctx.param_color("background");
  p.color = ctx.param_color("color");
  return std::make_shared<Texture>(glow_texture(p));
}

OpSpec glow_spec() {
  OpSpec s;
  s.name = "texture.glow";
  s.version = 1;
  s.doc = "A glow falling off from a centre towards a background colour.";
  s.output = ValueType::texture;
  s.params = {
      width_param(),
      height_param(),
      ParamSpec::Vector2("center", {0.5f, 0.5f}, 0.0, 1.0,
                         "Centre in texture coordinates, [x, y] from the top left."),
      ParamSpec::Vector2("radii", {0.5f, 0.5f}, 0.001, 4.0,
                         "Reach of the glow, [x, y] as fractions of the width and height."),
      ParamSpec::Real("power", 1.0, 0.01, 16.0,
                      "Falloff exponent: above 1 narrows the peak, below 1 widens it."),
      ParamSpec::Choice("shape", {"ellipse", "rect"}, "ellipse",
                        "Outline of the falloff: ellipse or rect (rectangle)."),
      ParamSpec::Rgba("background", glm::vec4(0.0f, 0.0f, 0.0f, 1.0f),
                      "Colour beyond the glow (sRGB)."),
      ParamSpec::Rgba("color", glm::vec4(1.0f), "Colour at the centre (sRGB)."),
  };
  s.run = run_glow;
  s.estimate = texture_estimate;
  return s;
}

const OpRegistration gradient_reg{gradient_spec()};
const OpRegistration cells_reg{cells_spec()};
const OpRegistration dots_reg{dots_spec()};
const OpRegistration bricks_reg{bricks_spec()};
const OpRegistration glow_reg{glow_spec()};

}  // namespace
}  // namespace kiln
