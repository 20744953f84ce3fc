// An independent check of tangent handedness in glTF previews and packs.
//
// glTF defines bitangent = cross(normal, tangent.xyz) * tangent.w, and since
// its UV origin is the image's top-left corner, that bitangent must point
// where v decreases: along -dP/dv of the surface. For every corner of every
// triangle that has a tangent, a normal and UVs, the check takes dP/dv from
// the triangle's own three positions and UVs and tests the sign of
// dot(cross(N, T.xyz) * T.w, -dP/dv) with the corner's own N and T; and,
// since a tangent reversed along with w keeps that sign, that T.xyz points
// toward +u (dot with dP/du positive).
//
// The files are read without kiln's glTF code (tinygltf, and Draco's decoder
// for KHR_draco_mesh_compression); packs through the pack reader, with the
// vertex formats decoded here from formats/pack/SPEC.md.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace kiln::test {

struct FrameCounts {
  uint64_t checked = 0;  // corners whose sign was tested
  uint64_t wrong = 0;    // of those, bitangent not toward -dP/dv
  // Of the wrong ones, corners whose vertex is shared with a triangle of the
  // opposite UV orientation: one tangent cannot suit both, so these would be
  // a mesh's limit rather than the generator's mistake.
  uint64_t wrong_at_fold = 0;
  // Checked corners whose tangent does not point toward +u (dot with the
  // triangle's dP/du not positive), whatever their bitangent.
  uint64_t tangent_reversed = 0;
  uint64_t skipped_uv = 0;          // corners of triangles with (near-)zero UV area
  uint64_t skipped_degenerate = 0;  // corners of triangles with (near-)zero area in space
  uint64_t skipped_other = 0;       // corners of primitives that cannot be checked (see notes)
  // Smallest cosine between the bitangent and -dP/dv over the checked
  // corners: how close the worst corner came to the other sign.
  double min_cosine = 1.0;

  void add(const FrameCounts& o);
  uint64_t skipped() const { return skipped_uv + skipped_degenerate + skipped_other; }
};

// One triangle list in one space (positions and tangents already through the
// node's transform, normals through its inverse transpose).
struct FramePrimitive {
  std::vector<glm::dvec3> positions;
  std::vector<glm::dvec3> normals;
  std::vector<glm::dvec4> tangents;
  std::vector<glm::dvec2> uvs;
  std::vector<uint32_t> indices;  // 3 per triangle
};

// A triangle is skipped when its area, in UV or in space, is at most this
// fraction of its longest edge squared: dP/dv is then undefined or noise.
inline constexpr double kDegenerateRatio = 1e-6;

// Counts one primitive's corners. `wrong_examples`, when given, receives a
// line for each of the first `max_examples` wrong corners, prefixed by `where`.
FrameCounts check_frames(const FramePrimitive& p, const std::string& where = "",
                         std::vector<std::string>* wrong_examples = nullptr,
                         size_t max_examples = 0);

struct FileReport {
  std::filesystem::path path;
  FrameCounts counts;
  std::vector<std::string> notes;           // primitives not checked, and why
  std::vector<std::string> wrong_examples;  // the first few wrong corners
  std::string error;                        // the file could not be read
};

// A .glb or .gltf file: every triangle primitive with TANGENT, NORMAL and the
// normal texture's TEXCOORD (0 without one), plain, KHR_mesh_quantization or
// KHR_draco_mesh_compression, in world space for each node that uses it.
FileReport check_gltf_file(const std::filesystem::path& path);

// A .kpack file: every triangle GeoBuffer with position, normal, tangent and
// uv0 (in its vertex layout or in a stream with one element per vertex).
FileReport check_kpack_file(const std::filesystem::path& path);

// One line: counts, minimum cosine and notes.
std::string describe(const FileReport& r, const std::string& name);

}  // namespace kiln::test
