// Texture warps: texture.transform, texture.distort, texture.twirl,
// texture.bulge, texture.paste and texture.resize.
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "baker/ops/texture_params.h"
#include "baker/texture/resize.h"
#include "baker/texture/sample.h"
#include "baker/texture/warp.h"

namespace kiln {
namespace {

ParamSpec filter_spec() {
  return ParamSpec::Choice("filter", {"bilinear", "nearest"}, "bilinear",
                           "Source sampling: bilinear blends four pixels, nearest takes one.");
}

ParamSpec centre_spec(const char* doc) {
  return ParamSpec::Vector2("centre", {0.5f, 0.5f}, 0.0, 1.0, doc);
}

Value run_transform(OpContext& ctx) {
  TransformParams p;
  p.rotate = ctx.param_float("rotate");
  p.scale = ctx.param_vec2("scale");
  p.offset = ctx.param_vec2("offset");
  p.centre = ctx.param_vec2("centre");
  p.width = texture_side(ctx, "width");
  p.height = texture_side(ctx, "height");
  p.edges = edges_param(ctx);
  p.filter = filter_param(ctx);
  return std::make_shared<Texture>(transform_texture(ctx.input_as<Texture>(0), p));
}

OpSpec transform_spec() {
  OpSpec s;
  s.name = "texture.transform";
  s.version = 1;
  s.doc = "Rotates, scales and moves a texture's content about a centre, optionally resampling.";
  s.inputs = {InputSpec{"in", ValueType::texture}};
  s.output = ValueType::texture;
  s.params = {
      ParamSpec::Real("rotate", 0.0, -3600.0, 3600.0,
                      "Rotation in degrees, clockwise as displayed (rows top to bottom)."),
      ParamSpec::Vector2("scale", {1.0f, 1.0f}, 0.01, 100.0,
                         "Content scale per axis; above 1 enlarges."),
      ParamSpec::Vector2("offset", {0.0f, 0.0f}, -16.0, 16.0,
                         "Movement in texture units (1 = the texture's width or height)."),
      centre_spec("Fixed point of rotation and scale, in texture units."),
      side_spec("width", 0, 0, "Output width in pixels; 0 keeps the input's width."),
      side_spec("height", 0, 0, "Output height in pixels; 0 keeps the input's height."),
      edges_spec(),
      filter_spec(),
  };
  s.run = run_transform;
  s.estimate = texture_estimate;
  return s;
}

Value run_distort(OpContext& ctx) {
  DistortParams p;
  p.amount = ctx.param_float("amount");
  p.edges = edges_param(ctx);
  p.filter = filter_param(ctx);
  const int in = ctx.input_index("in"), map = ctx.input_index("map");
  return std::make_shared<Texture>(
      distort_texture(ctx.input_as<Texture>(size_t(in)), ctx.input_as<Texture>(size_t(map)), p));
}

OpSpec distort_spec() {
  OpSpec s;
  s.name = "texture.distort";
  s.version = 1;
  s.doc = "Displaces every pixel by a map's red (x) and green (y); 0.5 is no displacement.";
  s.inputs = {InputSpec{"in", ValueType::texture}, InputSpec{"map", ValueType::texture}};
  s.output = ValueType::texture;
  s.params = {
      ParamSpec::Real("amount", 8.0, -1024.0, 1024.0,
                      "Displacement in pixels of the input at map value 0 or 1 (either way)."),
      edges_spec(),
      filter_spec(),
  };
  s.run = run_distort;
  return s;
}

Value run_twirl(OpContext& ctx) {
  TwirlParams p;
  p.angle = ctx.param_float("angle");
  p.radius = ctx.param_float("radius");
  p.centre = ctx.param_vec2("centre");
  p.edges = edges_param(ctx);
  p.filter = filter_param(ctx);
  return std::make_shared<Texture>(twirl_texture(ctx.input_as<Texture>(0), p));
}

OpSpec twirl_spec() {
  OpSpec s;
  s.name = "texture.twirl";
  s.version = 1;
  s.doc = "Swirls the content around a centre, the rotation fading to none at the radius.";
  s.inputs = {InputSpec{"in", ValueType::texture}};
  s.output = ValueType::texture;
  s.params = {
      ParamSpec::Real("angle", 90.0, -3600.0, 3600.0,
                      "Rotation in degrees at the centre, clockwise as displayed."),
      ParamSpec::Real("radius", 0.5, 0.0, 2.0,
                      "Reach in texture units of the smaller side; pixels beyond are unchanged."),
      centre_spec("Centre of the swirl, in texture units."),
      edges_spec(),
      filter_spec(),
  };
  s.run = run_twirl;
  return s;
}

Value run_bulge(OpContext& ctx) {
  BulgeParams p;
  p.amount = ctx.param_float("amount");
  p.radius = ctx.param_float("radius");
  p.centre = ctx.param_vec2("centre");
  p.edges = edges_param(ctx);
  p.filter = filter_param(ctx);
  return std::make_shared<Texture>(bulge_texture(ctx.input_as<Texture>(0), p));
}

OpSpec bulge_spec() {
  OpSpec s;
  s.name = "texture.bulge";
  s.version = 1;
  s.doc = "Magnifies (positive amount) or pinches (negative) the content around a centre.";
  s.inputs = {InputSpec{"in", ValueType::texture}};
  s.output = ValueType::texture;
  s.params = {
      ParamSpec::Real("amount", 0.5, -1.0, 1.0,
                      "Strength: 1 magnifies the centre most, -1 pinches it most, 0 is none."),
      ParamSpec::Real("radius", 0.5, 0.0, 2.0,
                      "Reach in texture units of the smaller side; pixels beyond are unchanged."),
      centre_spec("Centre of the bulge, in texture units."),
      edges_spec(),
      filter_spec(),
  };
  s.run = run_bulge;
  return s;
}

Value run_paste(OpContext& ctx) {
  PasteParams p;
  p.position = ctx.param_vec2("position");
  p.scale = ctx.param_vec2("scale");
  p.rotate = ctx.param_float("rotate");
  p.wrap = ctx.param_bool("wrap");
  p.filter = filter_param(ctx);
  const int bg = ctx.input_index("background"), image = ctx.input_index("image");
  std::shared_ptr<Texture> out = ctx.take_as<Texture>(size_t(bg));
  paste_texture(*out, ctx.input_as<Texture>(size_t(image)), p);
  return out;
}

OpSpec paste_spec() {
  OpSpec s;
  s.name = "texture.paste";
  s.version = 1;
  s.doc = "Blends a moved, scaled and rotated image over a background by the image's alpha.";
  s.inputs = {InputSpec{"background", ValueType::texture}, InputSpec{"image", ValueType::texture}};
  s.output = ValueType::texture;
  s.params = {
      ParamSpec::Vector2("position", {0.5f, 0.5f}, -1.0, 2.0,
                         "Where the image's centre lands, in background texture units."),
      ParamSpec::Vector2("scale", {1.0f, 1.0f}, 0.01, 100.0,
                         "Image scale per axis; 1 keeps its size in pixels."),
      ParamSpec::Real("rotate", 0.0, -3600.0, 3600.0,
                      "Image rotation in degrees, clockwise as displayed."),
      ParamSpec::Boolean("wrap", false,
                         "Continue the image across the background's edges (for tiling maps)."),
      filter_spec(),
  };
  s.run = run_paste;
  return s;
}

Value run_resize(OpContext& ctx) {
  const std::string filter = ctx.param_string("filter");
  if (!is_resize_filter(filter)) throw OpError("filter", "unknown filter '" + filter + "'");
  const int width = texture_side(ctx, "width"), height = texture_side(ctx, "height");
  try {
    return std::make_shared<Texture>(
        resize_texture(ctx.input_as<Texture>(0), width, height, filter));
  } catch (const std::runtime_error& e) {
    throw OpError("", e.what());
  }
}

OpSpec resize_spec() {
  OpSpec s;
  s.name = "texture.resize";
  s.version = 1;
  s.doc = "Resamples a texture to a new size with an OpenImageIO filter.";
  s.inputs = {InputSpec{"in", ValueType::texture}};
  s.output = ValueType::texture;
  s.params = {
      side_spec("width", 256, 1, "Output width in pixels."),
      side_spec("height", 256, 1, "Output height in pixels."),
      ParamSpec::Choice(
          "filter", std::vector<std::string>(std::begin(kResizeFilters), std::end(kResizeFilters)),
          "lanczos3", "Reconstruction filter: box, triangle, gaussian, lanczos3, blackman-harris."),
  };
  s.run = run_resize;
  s.estimate = texture_estimate;
  return s;
}

const OpRegistration transform_reg{transform_spec()};
const OpRegistration distort_reg{distort_spec()};
const OpRegistration twirl_reg{twirl_spec()};
const OpRegistration bulge_reg{bulge_spec()};
const OpRegistration paste_reg{paste_spec()};
const OpRegistration resize_reg{resize_spec()};

}  // namespace
}  // namespace kiln
