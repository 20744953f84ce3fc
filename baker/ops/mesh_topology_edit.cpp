// Topology edits: mesh.crease, mesh.smooth, mesh.extrude, mesh.bevel.
#include <memory>
#include <string>

#include "baker/mesh/adjacency.h"
#include "baker/mesh/bevel.h"
#include "baker/mesh/crease.h"
#include "baker/mesh/extrude.h"
#include "baker/mesh/select.h"
#include "baker/mesh/smooth.h"
#include "baker/ops/mesh_params.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"

namespace kiln {
namespace {

Value run_crease(OpContext& ctx) {
  std::shared_ptr<Mesh> mesh = ctx.take_as<Mesh>(0);
  const float weight = ctx.param_float("weight");
  if (ctx.param_string("edges") == "selected")
    crease_edges_by_mask(*mesh, selected_vertex_mask(*mesh), weight);
  else
    crease_edges_by_angle(*mesh, ctx.param_float("angle"), weight);
  return mesh;
}

OpSpec crease_spec() {
  return mesh_op_spec(
      "mesh.crease", 2,
      "Sets the subdivision crease weight of selected edges or of edges sharper than an angle.",
      {
          ParamSpec::Choice("edges", {"angle", "selected"}, "angle",
                            "Edges between faces more than `angle` apart, or edges with both "
                            "vertices selected."),
          ParamSpec::Real("angle", 30.0, 0.0, 180.0,
                          "Dihedral angle in degrees between face normals above which an edge is "
                          "creased."),
          ParamSpec::Real("weight", 10.0, 0.0, 10.0,
                          "Crease weight: 0 removes the crease, 10 is infinitely sharp, between "
                          "loses 1 per subdivision level."),
      },
      run_crease);
}

Value run_smooth(OpContext& ctx) {
  std::shared_ptr<Mesh> mesh = ctx.take_as<Mesh>(0);
  SmoothOptions o;
  o.iterations = ctx.param_int("iterations");
  o.lambda = ctx.param_float("lambda");
  o.mu = ctx.param_string("method") == "taubin" ? ctx.param_float("mu") : 0.0f;
  o.fix_boundary = ctx.param_string("boundary") == "fixed";
  const bool selected_only = only_selected(ctx);
  if (selected_only && !has_selection(*mesh)) return mesh;
  smooth_positions(*mesh, o, selected_only ? selected_vertex_mask(*mesh) : std::vector<uint8_t>{});
  return mesh;
}

OpSpec smooth_spec() {
  return mesh_op_spec(
      "mesh.smooth", 3,
      "Laplacian or Taubin smoothing of positions with uniform weights; normals recomputed "
      "smooth.",
      {
          ParamSpec::Choice("method", {"laplacian", "taubin"}, "taubin",
                            "Laplacian shrinks as it smooths; Taubin follows each step with an "
                            "inflating `mu` step."),
          ParamSpec::Integer("iterations", 10, 0, kMaxSmoothIterations,
                             "Smoothing steps (a lambda and a mu step each for Taubin)."),
          ParamSpec::Real("lambda", 0.5, 0.0, 1.0,
                          "Fraction of the way towards the neighbours' mean per step."),
          ParamSpec::Real("mu", -0.53, -1.0, 0.0,
                          "Taubin's inflating factor, below -lambda (-0.53 for lambda 0.5)."),
          ParamSpec::Choice("boundary", {"fixed", "slide"}, "fixed",
                            "Open boundary vertices stay put, or are smoothed along the boundary."),
          selection_param("Move every vertex, or only the selected ones (nothing when none is "
                          "selected)."),
      },
      run_smooth);
}

Value run_extrude(OpContext& ctx) {
  std::shared_ptr<Mesh> mesh = ctx.take_as<Mesh>(0);
  ExtrudeOptions o;
  o.distance = ctx.param_float("distance");
  if (ctx.param_string("along") == "direction") {
    o.direction = ctx.param_vec3("direction");
    if (glm::length(o.direction) == 0.0f)
      throw OpError("direction", "direction must not be zero when extruding along it");
  }
  o.segments = ctx.param_int("segments");
  o.inset = ctx.param_float("inset");
  o.scale = ctx.param_float("scale");
  const std::vector<uint8_t> faces = selected_face_mask(*mesh);
  extrude_faces(*mesh, faces, o);
  return mesh;
}

OpSpec extrude_spec() {
  return mesh_op_spec(
      "mesh.extrude", 2,
      "Extrudes the selected faces, adjacent ones together as regions, adding side walls on the "
      "region borders.",
      {
          ParamSpec::Real("distance", 0.25, -10000.0, 10000.0,
                          "How far the cap moves; negative pushes it in."),
          ParamSpec::Choice("along", {"normal", "direction"}, "normal",
                            "Each region along its average normal, or all along `direction`."),
          ParamSpec::Vector3("direction", glm::vec3(0.0f, 1.0f, 0.0f), -1.0, 1.0,
                             "Extrusion direction when `along` is direction (normalised)."),
          ParamSpec::Integer("segments", 1, 1, kMaxExtrudeSegments, "Rings of side quads."),
          ParamSpec::Real("inset", 0.0, 0.0, 0.99,
                          "Fraction by which the cap first shrinks towards its centre in place, "
                          "adding one ring."),
          ParamSpec::Real("scale", 1.0, 0.0, 100.0,
                          "The cap's size at the end of the extrusion, about its centre."),
      },
      run_extrude);
}

Value run_bevel(OpContext& ctx) {
  std::shared_ptr<Mesh> mesh = ctx.take_as<Mesh>(0);
  BevelOptions o;
  o.width = ctx.param_float("width");
  o.segments = ctx.param_int("segments");
  const Adjacency adj = build_adjacency(*mesh);
  const std::vector<uint8_t> edges =
      ctx.param_string("edges") == "selected"
          ? edges_between_vertices(*mesh, adj, selected_vertex_mask(*mesh))
          : edges_sharper_than(*mesh, adj, ctx.param_float("angle"));
  try {
    bevel_edges(*mesh, edges, o);
  } catch (const BevelError& e) {
    throw OpError(e.param(), e.what());
  }
  return mesh;
}

OpSpec bevel_spec() {
  return mesh_op_spec(
      "mesh.bevel", 2,
      "Chamfers (1 segment) or rounds edges sharper than an angle or between selected vertices; "
      "faces keep their planes, vertices with 3+ bevelled edges get a corner patch, and the new "
      "faces end up selected. Bevelled edges need two faces and their vertices closed fans; a "
      "width that overlaps along an edge, or more than two faces between two bevelled edges at a "
      "vertex, is an error.",
      {
          ParamSpec::Choice("edges", {"angle", "selected"}, "angle",
                            "Edges between faces more than `angle` apart, or edges with both "
                            "vertices selected (as mesh.crease)."),
          ParamSpec::Real("angle", 30.0, 0.0, 180.0,
                          "Dihedral angle in degrees between face normals above which an edge is "
                          "bevelled."),
          ParamSpec::Real("width", 0.1, 0.0, 10000.0,
                          "Distance of the new edges from the bevelled edge within each face; 0 "
                          "leaves the mesh unchanged, too wide for an edge is an error."),
          ParamSpec::Integer("segments", 1, 1, kMaxBevelSegments,
                             "Faces across each bevel: 1 is a flat chamfer, more follow a round "
                             "profile."),
      },
      run_bevel);
}

const OpRegistration bevel_reg{bevel_spec()};
const OpRegistration crease_reg{crease_spec()};
const OpRegistration extrude_reg{extrude_spec()};
const OpRegistration smooth_reg{smooth_spec()};

}  // namespace
}  // namespace kiln
