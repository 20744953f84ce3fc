// Parameter parsing shared by the texture ops.
#pragma once

#include <string>

#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "baker/texture/edges.h"
#include "baker/texture/sample.h"

namespace kiln {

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
