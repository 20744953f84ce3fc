// `kiln inspect`: summaries of .kpack and .glb files.
#pragma once

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

namespace kiln {

// Opens a pack, verifies every checksum, decodes every chunk and describes
// chunks, GeoBuffers, textures, materials and exports. Throws (PackError or
// std::runtime_error) naming the chunk and the problem when the pack is damaged.
nlohmann::json inspect_pack(const std::filesystem::path& path);

// Prints the summary of a .kpack or .glb (chosen by content, not extension),
// as text or JSON on stdout. Returns the process exit code: 0, or 1 with the
// problem on stderr when the file is damaged or of an unknown kind.
int run_inspect(const std::string& path, bool json);

}  // namespace kiln
