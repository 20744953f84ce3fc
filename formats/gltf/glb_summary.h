// A short description of a GLB file, for `kiln inspect`.
#pragma once

#include <cstdint>
#include <vector>

#include <nlohmann/json.hpp>

namespace kiln {

// Parses binary glTF bytes and counts what they hold:
//   {"meshes", "primitives", "vertices" (POSITION counts summed over
//    primitives), "triangles" (of triangle-list primitives), "lines" (of
//    line-list primitives), "materials"
//    (names, "" when unnamed), "images", "bytes" (file size), "generator"}.
// Nothing is decoded (images, Draco data), so Draco previews are counted
// too. Throws std::runtime_error ("GLB: ...") when the bytes are not a GLB
// file or name accessors that do not exist.
nlohmann::json summarize_glb(const std::vector<uint8_t>& bytes);

}  // namespace kiln
