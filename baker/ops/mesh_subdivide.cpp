// Mesh subdivision: mesh.subdivide.
#include <cstdint>
#include <memory>
#include <string>

#include "baker/mesh/subdivide.h"
#include "baker/ops/mesh_params.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"

namespace kiln {
namespace {

Value run_subdivide(OpContext& ctx) {
  SubdivideOptions o;
  o.levels = ctx.param_int("levels");
  o.boundary = ctx.param_string("boundary") == "edges" ? SubdivBoundary::edges_only
                                                       : SubdivBoundary::edges_and_corners;
  const std::string fvar = ctx.param_string("uv_linear");
  static const char* const kFVar[] = {"none",          "corners",    "corners_plus1",
                                      "corners_plus2", "boundaries", "all"};
  for (int i = 0; i < 6; ++i)
    if (fvar == kFVar[i]) o.fvar_linear = SubdivFVarLinear(i);
  o.normals = ctx.param_bool("normals");
  std::shared_ptr<const Mesh> in = ctx.share_as<Mesh>(0);
  // Known from the input alone, so refused before OpenSubdiv allocates.
  const size_t faces = subdivided_face_count(*in, o.levels);
  const uint64_t cap = ctx.limits().max_faces;
  if (faces > cap || faces > kMaxSubdivideFaces) {
    std::string msg = std::to_string(o.levels);
    msg += " levels would make ";
    msg += std::to_string(faces);
    msg += " faces, over the limit of ";
    if (faces > cap) {
      msg += std::to_string(cap);
      msg += "; use fewer levels, or raise the limit with --max-faces";
    } else {
      msg += std::to_string(kMaxSubdivideFaces);
      msg += " that 32-bit indices allow; use fewer levels";
    }
    throw OpError("levels", msg);
  }
  return std::make_shared<Mesh>(subdivide_catmull_clark(*in, o));
}

OpSpec subdivide_spec() {
  OpSpec s = mesh_op_spec(
      "mesh.subdivide", 3,
      "Catmull-Clark subdivision (OpenSubdiv) with edge creases, face-varying UVs and colours, "
      "smooth normals.",
      {
          ParamSpec::Integer("levels", 1, 0, kMaxSubdivideLevels,
                             "Subdivision steps; each turns an n-gon into n quads, a quad into 4."),
          ParamSpec::Choice("boundary", {"edges", "edges_and_corners"}, "edges_and_corners",
                            "Open boundaries: sharp edges only, or also pinned corners."),
          ParamSpec::Choice(
              "uv_linear",
              {"none", "corners", "corners_plus1", "corners_plus2", "boundaries", "all"},
              "corners_plus1",
              "Where UVs and colours interpolate linearly (OpenSubdiv FVarLinear)."),
          ParamSpec::Boolean("normals", true,
                             "Smooth corner normals on the result; off leaves none, for a later "
                             "mesh.normals (faces then shade flat)."),
      },
      run_subdivide);
  // Each level makes four corners of every corner (a quad per corner of an
  // n-gon, then four per quad), and a mesh's size follows its corners.
  s.estimate = [](const nlohmann::json& params, std::span<const uint64_t> input_bytes) {
    return largest_input_estimate(params, input_bytes) << (2 * params.at("levels").get<int>());
  };
  return s;
}

const OpRegistration subdivide_reg{subdivide_spec()};

}  // namespace
}  // namespace kiln
