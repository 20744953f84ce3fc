#include "packer/programs.h"

#include <stdexcept>

#include "packer/program_edges.h"
#include "packer/program_lines.h"
#include "packer/program_shadow.h"
#include "packer/program_sprites.h"
#include "packer/program_static.h"
#include "packer/surface_attributes.h"

namespace kiln {

void use_float32_storage(ProgramOptions& options) {
  options.position = PositionStorage::float32;
  options.normal = NormalStorage::float32;
  options.uv = UvStorage::float32;
  options.color = ColorStorage::float32;
}

std::vector<std::string> vertex_attributes(const ProgramOptions& options, const Mesh& mesh) {
  if (!options.attributes.empty()) return options.attributes;
  std::vector<std::string> out;
  for (const SurfaceAttribute& a : kSurfaceAttributes) {
    bool carried = true;  // position; normal, computed flat when the mesh has none
    if (a.id == Surface::tangent) carried = !mesh.corner_tangent.empty();
    if (a.id == Surface::uv0) carried = !mesh.corner_uv0.empty();
    if (a.id == Surface::uv1) carried = !mesh.corner_uv1.empty();
    if (a.id == Surface::color0) carried = !mesh.corner_color.empty();
    if (carried) out.emplace_back(a.name);
  }
  return out;
}

std::vector<GeoBuffer> build_program(const Mesh& mesh, const ProgramOptions& options) {
  const std::string& p = options.program;
  if (p == "static") return build_static(mesh, options);
  if (p == "dynamic") return build_dynamic(mesh, options);
  if (p == "sprites") return build_sprites(mesh, options);
  if (p == "trees") return build_trees(mesh, options);
  if (p == "thicklines") return build_thicklines(mesh, options);
  if (p == "outlines") return build_outlines(mesh, options);
  if (p == "finns") return build_finns(mesh, options);
  if (p == "shadow") return build_shadow(mesh, options);
  throw std::runtime_error("unknown program '" + p + "'");
}

}  // namespace kiln
