// Declarations and parsing shared by the mesh ops: the common op shape, the
// "selection" parameter and axis choices.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "baker/mesh/select.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"

namespace kiln {

// A mesh-producing op; by default with one mesh input "in", the shape of
// every mesh op but the generators (which pass no inputs) and the combiners.
inline OpSpec mesh_op_spec(std::string name, int version, std::string doc,
                           std::vector<ParamSpec> params, OpRun run,
                           std::vector<InputSpec> inputs = {InputSpec{"in", ValueType::mesh}}) {
  OpSpec s;
  s.name = std::move(name);
  s.version = version;
  s.doc = std::move(doc);
  s.inputs = std::move(inputs);
  s.output = ValueType::mesh;
  s.params = std::move(params);
  s.run = std::move(run);
  return s;
}

// The "selection" parameter ("all" or "selected"); `doc` says what the op
// does to the elements it covers.
inline ParamSpec selection_param(const char* doc) {
  return ParamSpec::Choice("selection", {"all", "selected"}, "all", doc);
}

// Whether the op's "selection" parameter asks for the selected elements only.
inline bool only_selected(const OpContext& ctx) {
  return ctx.param_string("selection") == "selected";
}

// The vertices the op's "selection" parameter covers, one flag per vertex.
inline std::vector<uint8_t> selection_vertex_mask(const OpContext& ctx, const Mesh& mesh) {
  return vertex_mask_for(mesh, only_selected(ctx));
}

// The faces the op's "selection" parameter covers, one flag per face.
inline std::vector<uint8_t> selection_face_mask(const OpContext& ctx, const Mesh& mesh) {
  return face_mask_for(mesh, only_selected(ctx));
}

// A choice of axis "x", "y" or "z".
inline ParamSpec axis_param(const char* name, const char* def, const char* doc) {
  return ParamSpec::Choice(name, {"x", "y", "z"}, def, doc);
}

// The axis parameter `name` as 0, 1 or 2.
inline int axis_index(const OpContext& ctx, const char* name) {
  const std::string s = ctx.param_string(name);
  return s == "x" ? 0 : s == "y" ? 1 : 2;
}

}  // namespace kiln
