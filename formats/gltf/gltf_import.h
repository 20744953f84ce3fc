// Reads the triangle meshes of a glTF 2.0 file (.gltf or .glb) into plain
// arrays, through tinygltf.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

namespace kiln {

class ReadScope;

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
// the bind pose. Every accessor and index is bounds-checked: throws
// std::runtime_error naming the path and the mesh, primitive and accessor at
// fault for a missing, truncated or malformed file, an index out of range, or
// an unsupported attribute format.
//
// The file is untrusted. It may be at most `max_file_bytes`, and so may each
// external buffer and the buffers' byteLengths together. Every buffer and
// image URI is percent-decoded and resolved through `scope` from the file's
// folder; a URI it refuses (scheme, absolute, `..` or link escape) is an error
// naming the file, "buffer N" or "image N" and the URI, even for an image:
// images are checked but never read (tinygltf is told they do not exist), as
// kiln does not decode the images of imported files. Nothing else is opened.
// The scene may hold at most `max_triangles` triangles, and 3 times as many
// vertices and indices, since nodes and primitives may share data.
ImportedScene read_gltf(const std::filesystem::path& path, const ReadScope& scope,
                        uint64_t max_file_bytes, uint64_t max_triangles);

// read_gltf on the bytes of a .gltf or .glb file (told apart by the GLB magic)
// called `name` in errors, whose URIs are relative to `folder`.
ImportedScene read_gltf_bytes(std::string_view bytes, const std::string& name,
                              const std::filesystem::path& folder, const ReadScope& scope,
                              uint64_t max_file_bytes, uint64_t max_triangles);

}  // namespace kiln
