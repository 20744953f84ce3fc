// Mesh primitives: mesh.grid, mesh.cube, mesh.sphere, mesh.icosphere,
// mesh.cylinder, mesh.cone, mesh.torus and mesh.disc.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <memory>
#include <string>
#include <utility>

#include "baker/mesh/primitives.h"
#include "baker/ops/mesh_params.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"

namespace kiln {
namespace {

// Counts given as a vector parameter ("segments": 2 or [2, 3, 4]) must be
// whole: the schema's vectors are real numbers.
template <int N>
glm::vec<N, int> whole_counts(const glm::vec<N, float>& v, const char* param) {
  glm::vec<N, int> out;
  for (int k = 0; k < N; ++k) {
    if (std::floor(v[k]) != v[k])
      throw OpError(param,
                    std::string(param) + " must be whole numbers, found " + std::to_string(v[k]));
    out[k] = int(v[k]);
  }
  return out;
}

// Rejects a shape over the face cap before anything is allocated, naming the
// count that grows it most (the largest of `counts`).
void check_faces(uint64_t faces, std::initializer_list<std::pair<const char*, int>> counts) {
  if (faces <= kMaxPrimitiveFaces) return;
  std::pair<const char*, int> worst = *counts.begin();
  for (const auto& c : counts)
    if (c.second > worst.second) worst = c;
  std::string msg = std::to_string(faces) + " faces is more than the limit of ";
  msg += std::to_string(kMaxPrimitiveFaces);
  msg += "; lower ";
  msg += worst.first;
  throw OpError(worst.first, msg);
}

ParamSpec facets_param(int def, int min) {
  return ParamSpec::Integer("facets", def, min, 4096,
                            "Quads around the axis (at least 3 for a full circle).");
}

ParamSpec arc_param() {
  return ParamSpec::Real("arc", 360.0, 0.01, 360.0, "Degrees of azimuth covered, from +Z.");
}

Value run_grid(OpContext& ctx) {
  const glm::ivec2 n = whole_counts(ctx.param_vec2("segments"), "segments");
  check_faces(uint64_t(n.x) * uint64_t(n.y), {{"segments", 0}});
  return std::make_shared<Mesh>(make_grid(ctx.param_vec2("size"), n));
}

OpSpec grid_spec() {
  return mesh_op_spec(
      "mesh.grid", 1,
      "An open flat grid in the XZ plane facing +Y, centred on the origin, UVs over [0, 1].",
      {
          ParamSpec::Vector2("size", glm::vec2(1.0f), 0.0001, 10000.0, "Extent along X and Z."),
          ParamSpec::Vector2("segments", glm::vec2(1.0f), 1.0, 4096.0,
                             "Quads along X and Z (whole numbers)."),
      },
      run_grid, {});
}

Value run_cube(OpContext& ctx) {
  const glm::ivec3 n = whole_counts(ctx.param_vec3("segments"), "segments");
  check_faces(2 * (uint64_t(n.x) * uint64_t(n.y) + uint64_t(n.y) * uint64_t(n.z) +
                   uint64_t(n.z) * uint64_t(n.x)),
              {{"segments", 0}});
  return std::make_shared<Mesh>(make_cube(ctx.param_vec3("size"), n));
}

OpSpec cube_spec() {
  return mesh_op_spec(
      "mesh.cube", 1,
      "A closed box centred on the origin, flat-shaded, each side UV-mapped to [0, 1].",
      {
          ParamSpec::Vector3("size", glm::vec3(1.0f), 0.0001, 10000.0,
                             "Edge lengths along X, Y, Z."),
          ParamSpec::Vector3("segments", glm::vec3(1.0f), 1.0, 1024.0,
                             "Quads along the X, Y and Z edges (whole numbers; one for all)."),
      },
      run_cube, {});
}

Value run_sphere(OpContext& ctx) {
  return std::make_shared<Mesh>(
      make_sphere(ctx.param_float("radius"), ctx.param_int("segments"), ctx.param_int("rings")));
}

OpSpec sphere_spec() {
  return mesh_op_spec("mesh.sphere", 1,
                      "A closed UV sphere centred on the origin, poles on Y, smooth normals.",
                      {
                          ParamSpec::Real("radius", 0.5, 0.0001, 10000.0, "Radius."),
                          ParamSpec::Integer("segments", 32, 3, 1024, "Vertices around each ring."),
                          ParamSpec::Integer("rings", 16, 2, 512, "Bands from pole to pole."),
                      },
                      run_sphere, {});
}

Value run_icosphere(OpContext& ctx) {
  return std::make_shared<Mesh>(make_icosphere(ctx.param_float("radius"), ctx.param_int("level")));
}

OpSpec icosphere_spec() {
  return mesh_op_spec(
      "mesh.icosphere", 1,
      "A closed geodesic sphere: a subdivided icosahedron, smooth normals, UVs on its net.",
      {
          ParamSpec::Real("radius", 0.5, 0.0001, 10000.0, "Radius."),
          ParamSpec::Integer(
              "level", 2, 0, 8,
              "Subdivisions: 20 * 4^level triangles (level 8: 1.3M, under the cap)."),
      },
      run_icosphere, {});
}

// mesh.cylinder and mesh.cone: the cone has a top radius (0 for an apex).
Value run_cylinder(OpContext& ctx, bool cone) {
  const float bottom = ctx.param_float("radius");
  const float top = cone ? ctx.param_float("top_radius") : bottom;
  const int facets = ctx.param_int("facets"), slices = ctx.param_int("slices");
  const int rings = ctx.param_int("rings");
  const bool caps = ctx.param_bool("caps");
  const float arc = ctx.param_float("arc");
  if (arc >= 360.0f && facets < 3)
    throw OpError("facets",
                  "a full circle needs at least 3 facets, found " + std::to_string(facets));
  const uint64_t f = uint64_t(facets), sl = uint64_t(slices), r = uint64_t(rings);
  const uint64_t cap_faces = caps ? (uint64_t(bottom > 0) + uint64_t(top > 0)) * f * r : 0;
  const uint64_t cut_faces = caps && arc < 360.0f ? 2 * sl * r : 0;
  check_faces(f * sl + cap_faces + cut_faces,
              {{"facets", facets}, {"slices", slices}, {"rings", rings}});
  return std::make_shared<Mesh>(
      make_cylinder(bottom, top, ctx.param_float("height"), facets, slices, rings, caps, arc));
}

std::vector<ParamSpec> cylinder_params(bool cone) {
  std::vector<ParamSpec> p = {
      ParamSpec::Real("radius", 0.5, 0.0001, 10000.0, cone ? "Bottom radius." : "Radius."),
  };
  if (cone)
    p.push_back(ParamSpec::Real("top_radius", 0.0, 0.0, 10000.0,
                                "Top radius; 0 makes an apex (one vertex)."));
  p.push_back(ParamSpec::Real("height", 1.0, 0.0001, 10000.0, "Extent along Y."));
  p.push_back(facets_param(32, 1));
  p.push_back(ParamSpec::Integer("slices", 1, 1, 4096, "Bands along Y."));
  p.push_back(
      ParamSpec::Integer("rings", 1, 1, 1024, "Bands from the axis to the rim on caps and cuts."));
  p.push_back(ParamSpec::Boolean(
      "caps", true, "Close the ends, and a partial arc's cut faces, into a closed solid."));
  p.push_back(arc_param());
  return p;
}

OpSpec cylinder_spec() {
  return mesh_op_spec(
      "mesh.cylinder", 1,
      "A cylinder along Y centred on the origin; capped it is closed, a partial arc a wedge.",
      cylinder_params(false), [](OpContext& ctx) { return run_cylinder(ctx, false); }, {});
}

OpSpec cone_spec() {
  return mesh_op_spec(
      "mesh.cone", 1,
      "A cone or frustum along Y centred on the origin, apex (one vertex) at the top.",
      cylinder_params(true), [](OpContext& ctx) { return run_cylinder(ctx, true); }, {});
}

Value run_torus(OpContext& ctx) {
  const int facets = ctx.param_int("facets"), slices = ctx.param_int("slices");
  const float arc = ctx.param_float("arc");
  if (arc >= 360.0f && slices < 3)
    throw OpError("slices", "a full ring needs at least 3 slices, found " + std::to_string(slices));
  check_faces(uint64_t(facets) * uint64_t(slices), {{"facets", facets}, {"slices", slices}});
  return std::make_shared<Mesh>(make_torus(ctx.param_float("major_radius"),
                                           ctx.param_float("minor_radius"), facets, slices,
                                           ctx.param_float("phase"), arc));
}

OpSpec torus_spec() {
  return mesh_op_spec(
      "mesh.torus", 1,
      "A torus around Y centred on the origin; closed (genus 1), a partial arc an open tube.",
      {
          ParamSpec::Real("major_radius", 0.5, 0.0001, 10000.0, "Radius of the ring."),
          ParamSpec::Real("minor_radius", 0.125, 0.0001, 10000.0, "Radius of the tube."),
          ParamSpec::Integer("facets", 16, 3, 4096, "Quads around the tube."),
          ParamSpec::Integer("slices", 32, 1, 4096,
                             "Quads along the ring (at least 3 for a full ring)."),
          ParamSpec::Real("phase", 0.0, -360.0, 360.0,
                          "Degrees the tube's vertices turn, from the outer equator towards +Y."),
          ParamSpec::Real("arc", 360.0, 0.01, 360.0, "Degrees of the ring covered, from +Z."),
      },
      run_torus, {});
}

Value run_disc(OpContext& ctx) {
  const float radius = ctx.param_float("radius"), inner = ctx.param_float("inner_radius");
  const int facets = ctx.param_int("facets"), rings = ctx.param_int("rings");
  if (inner >= radius)
    throw OpError("inner_radius", "inner_radius " + std::to_string(inner) +
                                      " must be less than radius " + std::to_string(radius));
  check_faces(uint64_t(facets) * uint64_t(rings), {{"facets", facets}, {"rings", rings}});
  return std::make_shared<Mesh>(make_disc(radius, inner, facets, rings));
}

OpSpec disc_spec() {
  return mesh_op_spec(
      "mesh.disc", 1,
      "An open flat disc or annulus in the XZ plane facing +Y, centred on the origin.",
      {
          ParamSpec::Real("radius", 0.5, 0.0001, 10000.0, "Outer radius."),
          ParamSpec::Real("inner_radius", 0.0, 0.0, 10000.0,
                          "Inner radius: 0 for a disc, else an annulus (less than radius)."),
          ParamSpec::Integer("facets", 32, 3, 4096, "Segments around."),
          ParamSpec::Integer("rings", 1, 1, 4096, "Bands from the inner to the outer radius."),
      },
      run_disc, {});
}

const OpRegistration grid_reg{grid_spec()};
const OpRegistration cube_reg{cube_spec()};
const OpRegistration sphere_reg{sphere_spec()};
const OpRegistration icosphere_reg{icosphere_spec()};
const OpRegistration cylinder_reg{cylinder_spec()};
const OpRegistration cone_reg{cone_spec()};
const OpRegistration torus_reg{torus_spec()};
const OpRegistration disc_reg{disc_spec()};

}  // namespace
}  // namespace kiln
