// The mesh-preparation programs an export can name, and what the rest of
// kiln must know of each: the one list that project checks, export options,
// previews and the packer consult. Header-only, so the project checker needs
// no link to the packer.
#pragma once

#include <array>
#include <string_view>

namespace kiln {

// What a program's GeoBuffers hold, and so how a preview draws them.
enum class ProgramShape {
  surface,        // triangles with the mesh's attributes
  sprite_quads,   // one camera-facing quad per point
  tree_quads,     // one upright quad per point
  thick_lines,    // quads along edges, widened in a shader
  edge_lines,     // edges a shader extrudes (silhouettes, fins)
  shadow_volume,  // the closed mesh and its extrusion
};

struct ProgramKind {
  std::string_view name;
  ProgramShape shape;
  bool shaded;         // drawn with the export's materials (shadow-volume input is not)
  bool in_scene;       // drawn by a game's main pass, so shown in the project's scene preview
  bool vertex_layout;  // takes the export's "vertex" settings
  bool sprite_quads;   // takes the export's "sprites" settings
  // Positions a game rewrites every frame: float32 unless the export says
  // otherwise, since a unorm16 box fitted to the rest pose would clamp motion.
  bool moving_positions;
};

inline constexpr std::array<ProgramKind, 8> kProgramKinds{{
    {"static", ProgramShape::surface, true, true, true, false, false},
    {"dynamic", ProgramShape::surface, true, true, true, false, true},
    {"sprites", ProgramShape::sprite_quads, true, true, false, true, false},
    {"trees", ProgramShape::tree_quads, true, true, false, true, false},
    {"thicklines", ProgramShape::thick_lines, true, true, false, false, false},
    {"outlines", ProgramShape::edge_lines, true, true, false, false, false},
    {"finns", ProgramShape::edge_lines, true, true, false, false, false},
    // Shadow-volume input feeds a stencil pass, never the colour pass: a
    // scene showing it would hide the meshes it shadows.
    {"shadow", ProgramShape::shadow_volume, false, false, false, false, false},
}};

// The program called `name`, or nullptr.
constexpr const ProgramKind* find_program_kind(std::string_view name) {
  for (const ProgramKind& k : kProgramKinds)
    if (k.name == name) return &k;
  return nullptr;
}

}  // namespace kiln
