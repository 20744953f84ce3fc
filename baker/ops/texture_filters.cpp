// Texture filters: texture.blur.
#include <memory>

#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "baker/ops/texture_params.h"
#include "baker/texture/blur.h"

namespace kiln {
namespace {

Value run_blur(OpContext& ctx) {
  BlurParams p;
  glm::vec2 radius = ctx.param_vec2("radius");
  p.radius_x = radius.x;
  p.radius_y = radius.y;
  p.passes = ctx.param_int("passes");
  p.edges = edges_param(ctx);
  std::shared_ptr<Texture> tex = ctx.take_as<Texture>(0);
  blur_texture(*tex, p);
  return tex;
}

OpSpec blur_spec() {
  OpSpec s;
  s.name = "texture.blur";
  s.version = 2;
  s.doc = "Blurs a texture with iterated box filters (3 passes approximate a Gaussian).";
  s.inputs = {InputSpec{"in", ValueType::texture}};
  s.output = ValueType::texture;
  s.params = {
      ParamSpec::Vector2("radius", {2.0f, 2.0f}, 0.0, 256.0,
                         "Box radius in pixels, [x, y] or one number for both (fractional)."),
      ParamSpec::Integer("passes", 3, 1, 5,
                         "Box filters per axis: 1 box, 2 triangle, 3 close to Gaussian."),
      edges_spec(),
  };
  s.run = run_blur;
  return s;
}

const OpRegistration blur_reg{blur_spec()};

}  // namespace
}  // namespace kiln
