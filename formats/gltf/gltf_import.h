// Reads the triangle meshes of a glTF 2.0 file (.gltf or .glb) into plain
// arrays, through tinygltf.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace kiln {

// One mesh primitive placed in the scene: attributes in world space (node
// transforms applied, normals and tangents renormalised, winding reversed
// under a mirroring transform), one entry per glTF vertex or empty when the
// primitive lacks it; strips and fans are expanded into the triangle list.
struct ImportedPrimitive {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;
  std::vector<glm::vec4> tangents;
  std::vector<glm::vec2> uv0;
  std::vector<glm::vec2> uv1;
  std::vector<glm::vec4> colors;    // linear RGBA (RGB gets alpha 1)
  std::vector<uint32_t> triangles;  // 3 vertex indices per triangle, counter-clockwise
  uint32_t material = 0;            // slot: the glTF material index, or the extra last slot
};

struct ImportedScene {
  std::vector<ImportedPrimitive> primitives;  // in node order (depth first), then primitive order
  // One slot per glTF material, in order, named as in the file; when some
  // primitive has no material, one more slot named "" comes last.
  std::vector<std::string> materials;
};

// Reads every mesh primitive reachable from the default scene's nodes (scene
// 0 when none is marked; every root node when the file has no scene). Modes
// TRIANGLES, TRIANGLE_STRIP and TRIANGLE_FAN are read; points and lines are
// errors, as are sparse accessors; morph targets are ignored and skins left in
// the bind pose. Images are not decoded. Every accessor and index is
// bounds-checked: throws std::runtime_error naming the path and the mesh,
// primitive and accessor at fault for a missing, truncated or malformed file,
// an index out of range, or an unsupported attribute format.
ImportedScene read_gltf(const std::filesystem::path& path);

}  // namespace kiln
