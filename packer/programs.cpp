#include "packer/programs.h"

#include <stdexcept>

#include "packer/program_edges.h"
#include "packer/program_lines.h"
#include "packer/program_shadow.h"
#include "packer/program_sprites.h"
#include "packer/program_static.h"

namespace kiln {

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
