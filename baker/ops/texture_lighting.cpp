// Normal maps and lighting: texture.normals, texture.light and texture.bump.
#include <memory>
#include <string>

#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "baker/ops/texture_params.h"
#include "baker/texture/lighting.h"
#include "baker/texture/normals.h"

namespace kiln {
namespace {

Value run_normals(OpContext& ctx) {
  NormalParams p;
  p.strength = ctx.param_float("strength");
  const std::string source = ctx.param_string("source");
  if (source == "luminance")
    p.source = HeightSource::luminance;
  else if (source == "red")
    p.source = HeightSource::red;
  else
    throw OpError("source", "unknown height source '" + source + "'");
  p.edges = edges_param(ctx);
  return std::make_shared<Texture>(height_to_normals(ctx.input_as<Texture>(0), p));
}

OpSpec normals_spec() {
  OpSpec s;
  s.name = "texture.normals";
  s.version = 1;
  s.doc = "Tangent-space normal map (glTF: +X right, +Y up, linear data) from a height map.";
  s.inputs = {InputSpec{"in", ValueType::texture}};
  s.output = ValueType::texture;
  s.params = {
      ParamSpec::Real("strength", 8.0, 0.0, 1000.0,
                      "Slope scale: height difference (0..1) per pixel is multiplied by it."),
      ParamSpec::Choice("source", {"luminance", "red"}, "luminance",
                        "Height from the Rec. 709 luminance of the stored RGB, or from red."),
      edges_spec(),
  };
  s.run = run_normals;
  return s;
}

std::vector<ParamSpec> light_params() {
  return {
      ParamSpec::Choice("type", {"directional", "point", "spot"}, "directional",
                        "directional: parallel rays; point: from position; spot: a cone."),
      ParamSpec::Vector3("position", {0.5f, 0.5f, 1.0f}, -100.0, 100.0,
                         "Point and spot: x right, y up (texture units, 0..1), z above it."),
      ParamSpec::Vector3("direction", {0.0f, 0.0f, -1.0f}, -1.0, 1.0,
                         "Directional and spot: the way the light travels (normalised)."),
      ParamSpec::Rgba("color", glm::vec4(1.0f), "Light colour (sRGB; alpha ignored)."),
      ParamSpec::Rgba("ambient", glm::vec4(0.0f, 0.0f, 0.0f, 1.0f),
                      "Light reaching every pixel regardless of its normal (sRGB; alpha ignored)."),
      ParamSpec::Real("cone_angle", 30.0, 0.0, 90.0, "Spot: half angle of the cone in degrees."),
      ParamSpec::Real("softness", 0.2, 0.0, 1.0,
                      "Spot: fraction of the cone angle over which the light fades out."),
  };
}

Light read_light(const OpContext& ctx) {
  Light l;
  const std::string type = ctx.param_string("type");
  if (type == "directional")
    l.type = LightType::directional;
  else if (type == "point")
    l.type = LightType::point;
  else if (type == "spot")
    l.type = LightType::spot;
  else
    throw OpError("type", "unknown light type '" + type + "'");
  l.position = ctx.param_vec3("position");
  l.direction = ctx.param_vec3("direction");
  if (l.type != LightType::point && glm::length(l.direction) < 1e-6f)
    throw OpError("direction", "direction must not be zero");
  l.color = glm::vec3(ctx.param_color("color"));
  l.ambient = glm::vec3(ctx.param_color("ambient"));
  l.cone_angle = ctx.param_float("cone_angle");
  l.softness = ctx.param_float("softness");
  return l;
}

Value run_light(OpContext& ctx) {
  const Light l = read_light(ctx);
  return std::make_shared<Texture>(light_normals(ctx.input_as<Texture>(0), l));
}

OpSpec light_spec() {
  OpSpec s;
  s.name = "texture.light";
  s.version = 1;
  s.doc = "Lambert diffuse lighting of a normal map by one light (sRGB output).";
  s.inputs = {InputSpec{"normals", ValueType::texture}};
  s.output = ValueType::texture;
  s.params = light_params();
  s.run = run_light;
  return s;
}

Value run_bump(OpContext& ctx) {
  const Light l = read_light(ctx);
  Specular spec;
  spec.color = glm::vec3(ctx.param_color("specular"));
  spec.power = ctx.param_float("power");
  const int ni = ctx.input_index("normals");
  const int ci = ctx.input_index("in");
  const Texture& normals = ctx.input_as<Texture>(size_t(ni));
  std::shared_ptr<Texture> tex = ctx.take_as<Texture>(size_t(ci));
  if (tex->width != normals.width || tex->height != normals.height) {
    std::string msg = "input 'in' is " + std::to_string(tex->width);
    msg += "x" + std::to_string(tex->height);
    msg += " but 'normals' is " + std::to_string(normals.width);
    msg += "x" + std::to_string(normals.height);
    throw OpError("", msg);
  }
  bump_texture(*tex, normals, l, spec);
  return tex;
}

OpSpec bump_spec() {
  OpSpec s;
  s.name = "texture.bump";
  s.version = 1;
  s.doc = "Lights a colour texture by a normal map: Lambert diffuse plus Blinn-Phong specular.";
  s.inputs = {InputSpec{"in", ValueType::texture}, InputSpec{"normals", ValueType::texture}};
  s.output = ValueType::texture;
  s.params = light_params();
  s.params.push_back(ParamSpec::Rgba("specular", glm::vec4(0.0f, 0.0f, 0.0f, 1.0f),
                                     "Highlight colour (sRGB; alpha ignored), black for none."));
  s.params.push_back(
      ParamSpec::Real("power", 32.0, 1.0, 4096.0, "Highlight exponent: higher is tighter."));
  s.run = run_bump;
  return s;
}

const OpRegistration normals_reg{normals_spec()};
const OpRegistration light_reg{light_spec()};
const OpRegistration bump_reg{bump_spec()};

}  // namespace
}  // namespace kiln
