// Deformers: mesh.bend, mesh.twist, mesh.noise and mesh.displace.
#include <memory>
#include <string>

#include "baker/mesh/deform.h"
#include "baker/mesh/select.h"
#include "baker/ops/mesh_params.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "baker/texture/sample.h"
#include "baker/texture/texture.h"

namespace kiln {
namespace {

// The deformers move the vertices the selection covers.
ParamSpec vertex_selection_param() {
  return selection_param(
      "Move every vertex, or only the selected ones (none when nothing is selected).");
}

Value run_bend(OpContext& ctx) {
  const int axis = axis_index(ctx, "axis");
  const int toward = axis_index(ctx, "toward");
  if (axis == toward) throw OpError("toward", "toward must differ from axis");
  const glm::vec2 range = ctx.param_vec2("range");
  if (!(range.y > range.x)) throw OpError("range", "range must run from low to high");
  std::shared_ptr<Mesh> mesh = ctx.take_as<Mesh>(0);
  bend_vertices(*mesh, selection_vertex_mask(ctx, *mesh), axis, toward, ctx.param_float("angle"),
                range.x, range.y);
  return mesh;
}

OpSpec bend_spec() {
  return mesh_op_spec(
      "mesh.bend", 1,
      "Bends the part of a mesh between two coordinates along an axis into a circular arc, "
      "continuing straight beyond it; normals follow.",
      {
          axis_param("axis", "y", "The axis the bent part runs along."),
          axis_param("toward", "x",
                     "The axis the bend curves towards (positive angles towards +toward)."),
          ParamSpec::Real("angle", 90.0, -3600.0, 3600.0, "Total bend over the range, in degrees."),
          ParamSpec::Vector2("range", glm::vec2(-0.5f, 0.5f), -100000.0, 100000.0,
                             "Low and high coordinate along the axis between which the arc lies."),
          vertex_selection_param(),
      },
      run_bend);
}

Value run_twist(OpContext& ctx) {
  std::shared_ptr<Mesh> mesh = ctx.take_as<Mesh>(0);
  twist_vertices(*mesh, selection_vertex_mask(ctx, *mesh), axis_index(ctx, "axis"),
                 ctx.param_float("degrees_per_unit"), ctx.param_vec3("center"));
  return mesh;
}

OpSpec twist_spec() {
  return mesh_op_spec(
      "mesh.twist", 1,
      "Rotates vertices about an axis by an angle growing along it, keeping their distance to "
      "the axis; normals follow.",
      {
          axis_param("axis", "y", "The twist axis."),
          ParamSpec::Real("degrees_per_unit", 90.0, -36000.0, 36000.0,
                          "Rotation per unit along the axis, counter-clockwise seen from +axis."),
          ParamSpec::Vector3("center", glm::vec3(0.0f), -100000.0, 100000.0,
                             "A point on the axis, where the rotation is zero."),
          vertex_selection_param(),
      },
      run_twist);
}

Value run_noise(OpContext& ctx) {
  NoiseParams p;
  p.amplitude = ctx.param_float("amplitude");
  p.frequency = ctx.param_float("frequency");
  p.octaves = ctx.param_int("octaves");
  p.persistence = ctx.param_float("persistence");
  p.seed = uint64_t(ctx.param_int("seed"));
  p.per_axis = ctx.param_string("direction") == "axes";
  p.axes = ctx.param_vec3("axes");
  std::shared_ptr<Mesh> mesh = ctx.take_as<Mesh>(0);
  noise_vertices(*mesh, selection_vertex_mask(ctx, *mesh), p);
  return mesh;
}

OpSpec noise_spec() {
  return mesh_op_spec(
      "mesh.noise", 1,
      "Displaces vertices by 3D gradient (Perlin) noise of their position, along their normals or "
      "per axis; normals follow.",
      {
          ParamSpec::Choice("direction", {"normal", "axes"}, "normal",
                            "Along each vertex's mean normal, or along X, Y, Z with three noises."),
          ParamSpec::Real("amplitude", 0.1, -10000.0, 10000.0, "Largest displacement, about."),
          ParamSpec::Real("frequency", 2.0, 0.0001, 10000.0,
                          "Noise cells per unit at the first octave."),
          ParamSpec::Integer("octaves", 3, 1, 12, "Noise layers, each at twice the frequency."),
          ParamSpec::Real("persistence", 0.5, 0.0, 1.0,
                          "Weight factor from one octave to the next."),
          ParamSpec::Integer("seed", 0, 0, 2147483647, "Seed of the noise."),
          ParamSpec::Vector3("axes", glm::vec3(1.0f), -100.0, 100.0,
                             "axes: amplitude factor per axis."),
          vertex_selection_param(),
      },
      run_noise);
}

Value run_displace(OpContext& ctx) {
  const int it = ctx.input_index("texture");
  if (it < 0) throw OpError("", "mesh.displace needs a texture input");
  const Texture& tex = ctx.input_as<Texture>(size_t(it));
  if (tex.width == 0 || tex.height == 0) throw OpError("", "the texture input is empty");
  const std::string ch = ctx.param_string("channel");
  const int channel = ch == "red" ? 0 : ch == "green" ? 1 : ch == "blue" ? 2 : 3;
  const float amount = ctx.param_float("amount"), mid = ctx.param_float("midpoint");
  std::shared_ptr<Mesh> mesh = ctx.take_as<Mesh>(size_t(ctx.input_index("in")));
  if (mesh->corner_uv0.empty() && mesh->corner_count() > 0)
    throw OpError("", "mesh.displace needs UVs (corner_uv0) on the mesh");
  // Mean of each vertex's corner samples, summed in corner order.
  std::vector<double> sum(mesh->vertex_count(), 0.0);
  std::vector<uint32_t> count(mesh->vertex_count(), 0);
  for (size_t c = 0; c < mesh->corner_count(); ++c) {
    const glm::vec2 uv = mesh->corner_uv0[c];
    const glm::vec4 s = sample_texture(tex, double(uv.x) * tex.width, double(uv.y) * tex.height,
                                       SampleFilter::bilinear, Edges::wrap);
    sum[mesh->corner_vertex[c]] += s[channel];
    ++count[mesh->corner_vertex[c]];
  }
  std::vector<float> offsets(mesh->vertex_count(), 0.0f);
  for (size_t v = 0; v < offsets.size(); ++v)
    if (count[v]) offsets[v] = amount * (float(sum[v] / count[v]) - mid);
  displace_vertices(*mesh, selection_vertex_mask(ctx, *mesh), offsets);
  return mesh;
}

OpSpec displace_spec() {
  return mesh_op_spec(
      "mesh.displace", 1,
      "Moves vertices along their mean normal by amount * (texture value - midpoint), the texture "
      "read at the corners' first UVs (wrapping, bilinear) and averaged per vertex.",
      {
          ParamSpec::Real("amount", 0.1, -10000.0, 10000.0,
                          "Displacement per unit of texture value."),
          ParamSpec::Real("midpoint", 0.5, 0.0, 1.0, "The texture value that does not move."),
          ParamSpec::Choice("channel", {"red", "green", "blue", "alpha"}, "red",
                            "The texture channel read as height."),
          vertex_selection_param(),
      },
      run_displace, {InputSpec{"in", ValueType::mesh}, InputSpec{"texture", ValueType::texture}});
}

const OpRegistration bend_reg{bend_spec()};
const OpRegistration twist_reg{twist_spec()};
const OpRegistration noise_reg{noise_spec()};
const OpRegistration displace_reg{displace_spec()};

}  // namespace
}  // namespace kiln
