// Selection ops: mesh.select and mesh.delete.
#include <memory>
#include <string>

#include "baker/mesh/select.h"
#include "baker/ops/mesh_params.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"

namespace kiln {
namespace {

// The mask `mode` produces for `target`, before it is combined with the current selection.
std::vector<uint8_t> mode_mask(const Mesh& m, const OpContext& ctx, const std::string& mode,
                               SelectTarget target) {
  const bool faces = target == SelectTarget::faces;
  const size_t n = faces ? m.face_count() : m.vertex_count();
  if (mode == "all") return std::vector<uint8_t>(n, 1);
  if (mode == "none") return std::vector<uint8_t>(n, 0);
  if (mode == "invert" || mode == "grow" || mode == "shrink") {
    std::vector<uint8_t> sel = faces ? selected_face_mask(m) : selected_vertex_mask(m);
    if (mode == "invert") {
      for (uint8_t& s : sel) s = s ? 0 : 1;
      return sel;
    }
    const int rings = ctx.param_int("rings");
    for (int i = 0; i < rings; ++i) {
      if (mode == "grow")
        sel = faces ? grow_faces(m, sel) : grow_vertices(m, sel);
      else
        sel = faces ? shrink_faces(m, sel) : shrink_vertices(m, sel);
    }
    return sel;
  }
  if (mode == "box") {
    const glm::vec3 lo = ctx.param_vec3("min"), hi = ctx.param_vec3("max");
    return faces ? faces_in_box(m, lo, hi) : vertices_in_box(m, lo, hi);
  }
  if (mode == "sphere") {
    const glm::vec3 c = ctx.param_vec3("center");
    const float r = ctx.param_float("radius");
    return faces ? faces_in_sphere(m, c, r) : vertices_in_sphere(m, c, r);
  }
  if (mode == "normal") {
    const glm::vec3 d = ctx.param_vec3("direction");
    if (d == glm::vec3(0.0f)) throw OpError("direction", "direction must not be zero");
    const float a = ctx.param_float("angle");
    return faces ? faces_by_normal(m, d, a) : vertices_by_normal(m, d, a);
  }
  if (mode == "random")
    return random_mask(n, uint64_t(ctx.param_int("seed")), ctx.param_float("percentage"));
  // material
  const uint32_t slot = uint32_t(ctx.param_int("slot"));
  return faces ? faces_by_material(m, slot) : vertices_by_material(m, slot);
}

SelectCombine parse_combine(const std::string& s) {
  if (s == "add") return SelectCombine::add;
  if (s == "subtract") return SelectCombine::subtract;
  if (s == "intersect") return SelectCombine::intersect;
  return SelectCombine::replace;
}

Value run_select(OpContext& ctx) {
  std::shared_ptr<Mesh> mesh = ctx.take_as<Mesh>(0);
  const SelectTarget target =
      ctx.param_string("target") == "vertices" ? SelectTarget::vertices : SelectTarget::faces;
  const std::vector<uint8_t> mask = mode_mask(*mesh, ctx, ctx.param_string("mode"), target);
  apply_selection(*mesh, target, mask, parse_combine(ctx.param_string("combine")));
  return mesh;
}

OpSpec select_spec() {
  return mesh_op_spec(
      "mesh.select", 1,
      "Selects faces or vertices by a rule and combines that with the current selection; selecting "
      "faces selects their vertices, selecting vertices selects the faces they cover entirely.",
      {
          ParamSpec::Choice(
              "mode",
              {"all", "none", "invert", "box", "sphere", "normal", "random", "material", "grow",
               "shrink"},
              "all",
              "Rule: everything, nothing, the current selection inverted, face centroids "
              "or vertices in a box or sphere, faces facing a direction (vertices: any "
              "adjacent face), random, by material slot, or the current selection grown "
              "or shrunk by rings of neighbours sharing a vertex (vertices: an edge)."),
          ParamSpec::Choice("target", {"faces", "vertices"}, "faces",
                            "Whether the rule picks faces or vertices."),
          ParamSpec::Choice(
              "combine", {"replace", "add", "subtract", "intersect"}, "replace",
              "How the rule's picks combine with the current selection of the target."),
          ParamSpec::Vector3("min", glm::vec3(-0.5f), -100000.0, 100000.0,
                             "box: lowest corner (inclusive)."),
          ParamSpec::Vector3("max", glm::vec3(0.5f), -100000.0, 100000.0,
                             "box: highest corner (inclusive)."),
          ParamSpec::Vector3("center", glm::vec3(0.0f), -100000.0, 100000.0, "sphere: centre."),
          ParamSpec::Real("radius", 0.5, 0.0, 100000.0, "sphere: radius (inclusive)."),
          ParamSpec::Vector3("direction", glm::vec3(0.0f, 1.0f, 0.0f), -1.0, 1.0,
                             "normal: the direction faces should face; normalised, not zero."),
          ParamSpec::Real(
              "angle", 45.0, 0.0, 180.0,
              "normal: largest angle in degrees between a face normal and the direction."),
          ParamSpec::Integer("seed", 0, 0, 2147483647, "random: seed of the portable sequence."),
          ParamSpec::Real("percentage", 50.0, 0.0, 100.0,
                          "random: chance in percent that each face or vertex is picked."),
          ParamSpec::Integer("slot", 0, 0, 65535, "material: the material slot to pick."),
          ParamSpec::Integer("rings", 1, 1, 64, "grow, shrink: how many rings of neighbours."),
      },
      run_select);
}

Value run_delete(OpContext& ctx) {
  std::shared_ptr<Mesh> mesh = ctx.take_as<Mesh>(0);
  delete_faces(*mesh, selected_face_mask(*mesh));
  return mesh;
}

OpSpec delete_spec() {
  return mesh_op_spec(
      "mesh.delete", 1,
      "Removes the selected faces and the vertices left unused, then clears the selection; with "
      "nothing selected the mesh is unchanged.",
      {}, run_delete);
}

const OpRegistration select_reg{select_spec()};
const OpRegistration delete_reg{delete_spec()};

}  // namespace
}  // namespace kiln
