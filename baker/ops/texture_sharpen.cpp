// Texture sharpening: texture.sharpen.
#include <memory>
#include <string>

#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "baker/ops/texture_params.h"
#include "baker/texture/sharpen.h"

namespace kiln {
namespace {

Value run_sharpen(OpContext& ctx) {
  SharpenParams p;
  p.amount = ctx.param_float("amount");
  p.radius = ctx.param_float("radius");
  p.edges = edges_param(ctx);
  std::shared_ptr<Texture> tex = ctx.take_as<Texture>(0);
  sharpen_texture(*tex, p);
  return tex;
}

OpSpec sharpen_spec() {
  OpSpec s;
  s.name = "texture.sharpen";
  s.version = 2;
  s.doc = "Unsharp mask: adds the difference from a blurred copy to the colour channels.";
  s.inputs = {InputSpec{"in", ValueType::texture}};
  s.output = ValueType::texture;
  s.params = {
      ParamSpec::Real("amount", 1.0, 0.0, 20.0, "Strength of the sharpening; 0 changes nothing."),
      ParamSpec::Real("radius", 2.0, 0.0, 256.0, "Radius of the blurred copy in pixels."),
      edges_spec(),
  };
  s.run = run_sharpen;
  return s;
}

const OpRegistration sharpen_reg{sharpen_spec()};

}  // namespace
}  // namespace kiln
