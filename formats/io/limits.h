// Caps on what one bake's input may demand. A project file may come from a
// stranger (a pull request, an upload), so every size it controls is checked
// against these before anything is allocated; `kiln bake --max-...` flags
// override each one (SECURITY.md lists them).
#pragma once

#include <cstddef>
#include <cstdint>

namespace kiln {

// The largest texture side any override may ask for: 32768^2 RGBA16 texels
// are 8 GiB, and pack chunks store sides in 16 bits.
inline constexpr int kTextureSideCeiling = 32768;

struct Limits {
  // Width and height of any texture an op makes or imports.
  int max_texture_side = 8192;
  // Faces of a mesh.subdivide, mesh.multiply, mesh.merge or merging
  // mesh.mirror result, counted from the input and the parameters before the
  // op runs; also the triangles a glTF import may produce (nodes can
  // instance one mesh many times).
  uint64_t max_faces = uint64_t(16) << 20;
  // Size of any one file an op imports (meshes, images, fonts, glTF buffers),
  // and of all the buffers of one glTF together.
  uint64_t max_import_bytes = uint64_t(256) << 20;
  // Ops in a project, its includes counted.
  size_t max_ops = 100000;
  // Includes within includes, the root file being depth 0.
  size_t max_include_depth = 32;
  // Memory the results of one bake may hold at once; the evaluator runs
  // fewer ops side by side to stay below it, and refuses an op that cannot
  // fit even alone. 0: half of the machine's physical memory.
  uint64_t max_memory = 0;
};

}  // namespace kiln
