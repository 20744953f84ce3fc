// Per-face and per-corner attributes: mesh.material, mesh.color, mesh.uvproject and mesh.flip.
#include <memory>
#include <string>

#include "baker/mesh/select.h"
#include "baker/mesh/transform.h"
#include "baker/mesh/uv_project.h"
#include "baker/ops/mesh_params.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "baker/texture/lighting.h"

namespace kiln {
namespace {

// These ops change the faces the selection covers.
ParamSpec face_selection_param() {
  return selection_param(
      "Change every face, or only the selected ones (none when nothing is selected).");
}

Value run_material(OpContext& ctx) {
  std::shared_ptr<Mesh> mesh = ctx.take_as<Mesh>(0);
  const std::vector<uint8_t> mask = selection_face_mask(ctx, *mesh);
  const uint32_t slot = uint32_t(ctx.param_int("slot"));
  for (size_t f = 0; f < mesh->face_count(); ++f)
    if (mask[f]) mesh->face_material[f] = slot;
  return mesh;
}

OpSpec material_spec() {
  return mesh_op_spec("mesh.material", 1,
                      "Sets the material slot of every face or of the selected faces.",
                      {
                          ParamSpec::Integer("slot", 0, 0, 65535,
                                             "Material slot, an index into an export's materials."),
                          face_selection_param(),
                      },
                      run_material);
}

Value run_color(OpContext& ctx) {
  const glm::vec4 srgb = ctx.param_color("color");
  const glm::vec4 linear(srgb_to_linear(srgb.r), srgb_to_linear(srgb.g), srgb_to_linear(srgb.b),
                         srgb.a);
  std::shared_ptr<Mesh> mesh = ctx.take_as<Mesh>(0);
  const std::vector<uint8_t> mask = selection_face_mask(ctx, *mesh);
  if (mesh->corner_color.empty()) mesh->corner_color.assign(mesh->corner_count(), glm::vec4(1.0f));
  for (size_t f = 0; f < mesh->face_count(); ++f)
    if (mask[f])
      for (uint32_t c = mesh->face_begin[f]; c < mesh->face_begin[f + 1]; ++c)
        mesh->corner_color[c] = linear;
  return mesh;
}

OpSpec color_spec() {
  return mesh_op_spec(
      "mesh.color", 1,
      "Sets the corner colours of every face or of the selected faces (stored linear; corners "
      "without a colour before become opaque white).",
      {
          ParamSpec::Rgba("color", glm::vec4(1.0f),
                          "The colour, given sRGB-encoded like texture ops."),
          face_selection_param(),
      },
      run_color);
}

Value run_uvproject(OpContext& ctx) {
  UvProjectParams p;
  const std::string mode = ctx.param_string("mode");
  p.mode = mode == "box"           ? UvProjection::box
           : mode == "cylindrical" ? UvProjection::cylindrical
           : mode == "spherical"   ? UvProjection::spherical
                                   : UvProjection::planar;
  p.axis = axis_index(ctx, "axis");
  p.scale = ctx.param_vec2("scale");
  p.offset = ctx.param_vec2("offset");
  std::shared_ptr<Mesh> mesh = ctx.take_as<Mesh>(0);
  uv_project(*mesh, p, selection_face_mask(ctx, *mesh));
  return mesh;
}

OpSpec uvproject_spec() {
  return mesh_op_spec(
      "mesh.uvproject", 1,
      "Writes the first UVs by planar, box, cylindrical or spherical projection fitted to the "
      "mesh's bounds; faces across the wrap seam get u > 1.",
      {
          ParamSpec::Choice(
              "mode", {"planar", "box", "cylindrical", "spherical"}, "planar",
              "Projection: along the axis, per face along its main axis, or around the "
              "axis."),
          axis_param("axis", "y",
                     "planar: the projection direction; cylindrical, spherical: the pole axis."),
          ParamSpec::Vector2("scale", glm::vec2(1.0f), -10000.0, 10000.0,
                             "UV scale after fitting the bounds to [0, 1] (repeats)."),
          ParamSpec::Vector2("offset", glm::vec2(0.0f), -10000.0, 10000.0,
                             "UV offset, added last."),
          face_selection_param(),
      },
      run_uvproject);
}

Value run_flip(OpContext& ctx) {
  std::shared_ptr<Mesh> mesh = ctx.take_as<Mesh>(0);
  flip_faces(*mesh, selection_face_mask(ctx, *mesh));
  return mesh;
}

OpSpec flip_spec() {
  return mesh_op_spec("mesh.flip", 1,
                      "Turns faces inside out: reverses their winding and their normals.",
                      {face_selection_param()}, run_flip);
}

const OpRegistration material_reg{material_spec()};
const OpRegistration color_reg{color_spec()};
const OpRegistration uvproject_reg{uvproject_spec()};
const OpRegistration flip_reg{flip_spec()};

}  // namespace
}  // namespace kiln
