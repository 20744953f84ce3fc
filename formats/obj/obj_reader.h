// A small, strict Wavefront OBJ reader: polygon meshes only (v, vt, vn, f, o,
// g, usemtl; s and mtllib are accepted and ignored, mtllib paths checked).
// Written here rather than taken from a library because that subset is a few
// hundred lines, and a reader of our own can be strict (an unknown statement
// is an error, not a silent skip) and report every error with its line number.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

namespace kiln {

class ReadScope;

// Marks a corner without a texture coordinate or normal.
inline constexpr uint32_t kObjNone = UINT32_MAX;

// The file's arrays as stored: corners index them separately, 0-based.
struct ObjMesh {
  std::vector<glm::vec3> positions;  // v
  std::vector<glm::vec3> colors;     // the common "v x y z r g b" extension; empty or one per v
  std::vector<glm::vec2> uvs;        // vt (u, v as in the file: v up)
  std::vector<glm::vec3> normals;    // vn (as in the file, not normalised)
  // Face f owns corners [face_begin[f], face_begin[f + 1]).
  std::vector<uint32_t> face_begin{0};
  std::vector<uint32_t> corner_position;
  std::vector<uint32_t> corner_uv;      // kObjNone when the face has no vt
  std::vector<uint32_t> corner_normal;  // kObjNone when the face has no vn
  // Per face: its slot in `materials`.
  std::vector<uint32_t> face_material;
  // Slot names in order of first use by a face: each face takes the name of
  // the latest o, g or usemtl statement before it ("" before any).
  std::vector<std::string> materials;

  size_t face_count() const { return face_begin.size() - 1; }
};

// Parses OBJ text. Throws std::runtime_error "line N: ..." on a malformed or
// unsupported statement, a face with fewer than 3 corners or corners of mixed
// forms, an index of 0 or out of range (negative indices count back from the
// latest element), a non-finite number, or more than 2^32 - 2 elements. With
// a `scope`, each mtllib argument is resolved through it from `folder` (the
// library is never read) and one it refuses is an error quoting the path.
ObjMesh parse_obj(std::string_view text, const ReadScope* scope = nullptr,
                  const std::filesystem::path& folder = {});

// parse_obj with errors prefixed by the quoted `name`.
ObjMesh read_obj_text(std::string_view text, const std::string& name, const ReadScope* scope,
                      const std::filesystem::path& folder);

// Reads a file of at most `max_file_bytes` and parses it, its mtllib paths
// checked through `scope` from the file's folder; errors are parse_obj's
// prefixed with the path, and a missing, unreadable or oversized file.
ObjMesh read_obj(const std::filesystem::path& path, const ReadScope& scope,
                 uint64_t max_file_bytes);

}  // namespace kiln
