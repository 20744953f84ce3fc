// The mesh-preparation programs an export can name, and what the rest of
// kiln must know of each: the one list that project checks, export options,
// previews and the packer consult. Header-only, so the project checker needs
// no link to the packer.
#pragma once

#include <array>
#include <string_view>

namespace kiln {

struct ProgramKind {
  std::string_view name;
  bool shaded;         // drawn with the export's materials (shadow-volume input is not)
  bool in_scene;       // drawn by a game's main pass, so shown in the project's scene preview
  bool vertex_layout;  // takes the export's "vertex" settings
  bool sprite_quads;   // takes the export's "sprites" settings
};

inline constexpr std::array<ProgramKind, 8> kProgramKinds{{
    {"static", true, true, true, false},
    {"dynamic", true, true, true, false},
    {"sprites", true, true, false, true},
    {"trees", true, true, false, true},
    {"thicklines", true, true, false, false},
    {"outlines", true, true, false, false},
    {"finns", true, true, false, false},
    // Shadow-volume input feeds a stencil pass, never the colour pass: a
    // scene showing it would hide the meshes it shadows.
    {"shadow", false, false, false, false},
}};

// The program called `name`, or nullptr.
constexpr const ProgramKind* find_program_kind(std::string_view name) {
  for (const ProgramKind& k : kProgramKinds)
    if (k.name == name) return &k;
  return nullptr;
}

}  // namespace kiln
