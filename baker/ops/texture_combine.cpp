// Combining textures: texture.merge and texture.mask.
#include <memory>
#include <string>

#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "baker/texture/combine.h"

namespace kiln {
namespace {

std::string size_text(const Texture& t) {
  std::string s = std::to_string(t.width);
  s += "x";
  s += std::to_string(t.height);
  return s;
}

MergeMode merge_mode(const std::string& name) {
  if (name == "add") return MergeMode::add;
  if (name == "sub") return MergeMode::sub;
  if (name == "mul") return MergeMode::mul;
  if (name == "difference") return MergeMode::difference;
  if (name == "alpha") return MergeMode::alpha;
  if (name == "brightness") return MergeMode::brightness;
  if (name == "hardlight") return MergeMode::hardlight;
  if (name == "screen") return MergeMode::screen;
  if (name == "min") return MergeMode::min;
  if (name == "max") return MergeMode::max;
  if (name == "addsmooth") return MergeMode::addsmooth;
  throw OpError("mode", "unknown mode '" + name + "'");
}

Value run_merge(OpContext& ctx) {
  const MergeMode mode = merge_mode(ctx.param_string("mode"));
  const size_t n = ctx.input_count();
  if (n == 0) throw OpError("", "texture.merge needs at least one input");
  // Checked before any work so that a mismatch never leaves a half-merged result.
  const Texture& first = ctx.input_as<Texture>(0);
  for (size_t i = 1; i < n; ++i) {
    const Texture& t = ctx.input_as<Texture>(i);
    if (t.width != first.width || t.height != first.height) {
      std::string msg = "input ";
      msg += std::to_string(i);
      msg += " is ";
      msg += size_text(t);
      msg += " but input 0 is ";
      msg += size_text(first);
      msg += "; all inputs must have the same size";
      throw OpError("", msg);
    }
  }
  std::shared_ptr<Texture> acc = ctx.take_as<Texture>(0);
  for (size_t i = 1; i < n; ++i) merge_into(*acc, ctx.input_as<Texture>(i), mode);
  return acc;
}

OpSpec merge_spec() {
  OpSpec s;
  s.name = "texture.merge";
  s.version = 1;
  s.doc = "Blends any number of equal-size textures left to right with one blend mode.";
  s.inputs = {InputSpec{"in", ValueType::texture, true, false}};
  s.output = ValueType::texture;
  s.params = {
      ParamSpec::Choice("mode",
                        {"add", "sub", "mul", "difference", "alpha", "brightness", "hardlight",
                         "screen", "min", "max", "addsmooth"},
                        "add",
                        "Blend of each later input into the result so far; all but alpha (over, "
                        "straight alpha) act on RGBA alike."),
  };
  s.run = run_merge;
  return s;
}

MaskMode mask_mode(const std::string& name) {
  if (name == "mix") return MaskMode::mix;
  if (name == "add") return MaskMode::add;
  if (name == "sub") return MaskMode::sub;
  if (name == "mul") return MaskMode::mul;
  throw OpError("mode", "unknown mode '" + name + "'");
}

Value run_mask(OpContext& ctx) {
  const MaskMode mode = mask_mode(ctx.param_string("mode"));
  const int ia = ctx.input_index("a"), ib = ctx.input_index("b"), im = ctx.input_index("mask");
  if (ia < 0 || ib < 0 || im < 0) throw OpError("", "texture.mask needs inputs a, b and mask");
  const Texture& a = ctx.input_as<Texture>(size_t(ia));
  for (const auto& [name, i] : {std::pair<const char*, int>{"b", ib}, {"mask", im}}) {
    const Texture& t = ctx.input_as<Texture>(size_t(i));
    if (t.width != a.width || t.height != a.height) {
      std::string msg = "input ";
      msg += name;
      msg += " is ";
      msg += size_text(t);
      msg += " but input a is ";
      msg += size_text(a);
      msg += "; all inputs must have the same size";
      throw OpError("", msg);
    }
  }
  std::shared_ptr<Texture> out = ctx.take_as<Texture>(size_t(ia));
  mask_into(*out, ctx.input_as<Texture>(size_t(ib)), ctx.input_as<Texture>(size_t(im)), mode);
  return out;
}

OpSpec mask_spec() {
  OpSpec s;
  s.name = "texture.mask";
  s.version = 1;
  s.doc = "Blends b into a weighted by the mask's red channel (grey masks: any channel).";
  s.inputs = {InputSpec{"a", ValueType::texture}, InputSpec{"b", ValueType::texture},
              InputSpec{"mask", ValueType::texture}};
  s.output = ValueType::texture;
  s.params = {
      ParamSpec::Choice("mode", {"mix", "add", "sub", "mul"}, "mix",
                        "Where the mask is white: mix gives b, add a+b, sub a-b, mul a*b; black "
                        "keeps a."),
  };
  s.run = run_mask;
  return s;
}

const OpRegistration merge_reg{merge_spec()};
const OpRegistration mask_reg{mask_spec()};

}  // namespace
}  // namespace kiln
