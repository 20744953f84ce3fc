// Parameter parsing shared by the texture ops.
#pragma once

#include <cstdint>
#include <span>
#include <string>

#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "baker/texture/edges.h"
#include "baker/texture/sample.h"

namespace kiln {

// The declaration of a texture side parameter ("width", "height"). The range
// reaches kTextureSideCeiling so that --max-texture-side can raise the cap
// that texture_side() enforces; `min` is 0 where 0 means "the input's".
inline ParamSpec side_spec(const char* name, int def, int min, const char* doc) {
  return ParamSpec::Integer(name, def, min, kTextureSideCeiling, doc);
}

// Throws OpError(param) when `side` is over the bake's --max-texture-side.
inline void check_texture_side(const OpContext& ctx, const char* param, int side) {
  const int cap = ctx.limits().max_texture_side;
  if (side <= cap) return;
  std::string msg = param;
  msg += " ";
  msg += std::to_string(side);
  msg += " is over the limit of ";
  msg += std::to_string(cap);
  msg += " texels per side; --max-texture-side raises it (up to ";
  msg += std::to_string(kTextureSideCeiling);
  msg += ")";
  throw OpError(param, msg);
}

// The op's side parameter `name`, checked by check_texture_side.
inline int texture_side(const OpContext& ctx, const char* name) {
  const int side = ctx.param_int(name);
  check_texture_side(ctx, name, side);
  return side;
}

// The result estimate (OpSpec::estimate) of an op that makes a "width" x
// "height" texture: 8 bytes a texel. A side of 0 (the input's) falls back to
// the largest input.
inline uint64_t texture_estimate(const nlohmann::json& params,
                                 std::span<const uint64_t> input_bytes) {
  const int w = params.at("width").get<int>(), h = params.at("height").get<int>();
  if (w > 0 && h > 0) return uint64_t(w) * uint64_t(h) * 8;
  return largest_input_estimate(params, input_bytes);
}

// The declaration of the "edges" parameter, default wrap.
inline ParamSpec edges_spec() {
  return ParamSpec::Choice("edges", {"wrap", "clamp"}, "wrap",
                           "Beyond the border: wrap reads the opposite side (tiling stays tiling), "
                           "clamp repeats the border.");
}

// The op's "edges" parameter ("wrap" or "clamp").
inline Edges edges_param(const OpContext& ctx) {
  const std::string name = ctx.param_string("edges");
  Edges e;
  if (!parse_edges(name, e)) throw OpError("edges", "unknown edge mode '" + name + "'");
  return e;
}

// The op's "filter" parameter ("nearest" or "bilinear").
inline SampleFilter filter_param(const OpContext& ctx) {
  const std::string name = ctx.param_string("filter");
  SampleFilter f;
  if (!parse_sample_filter(name, f)) throw OpError("filter", "unknown filter '" + name + "'");
  return f;
}

}  // namespace kiln
