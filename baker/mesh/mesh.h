// The mesh value: flat arrays. Positions are shared per vertex; faces are
// ranges of one corner array (any degree >= 3); normals, UVs and colours are
// stored per corner (face-varying), so seams cost nothing in the topology.
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace kiln {

struct Mesh {
  // Per vertex.
  std::vector<glm::vec3> positions;

  // Face f owns corners [face_begin[f], face_begin[f + 1]); face_begin has
  // face_count() + 1 entries (a single 0 for an empty mesh).
  std::vector<uint32_t> face_begin{0};
  // Per corner: the vertex it sits on.
  std::vector<uint32_t> corner_vertex;

  // Per corner attributes: empty, or one entry per corner.
  std::vector<glm::vec3> corner_normal;
  std::vector<glm::vec2> corner_uv0;

  // Per face: material slot (index into an export's "materials").
  std::vector<uint32_t> face_material;

  size_t vertex_count() const { return positions.size(); }
  size_t face_count() const { return face_begin.size() - 1; }
  size_t corner_count() const { return corner_vertex.size(); }
  uint32_t face_size(size_t f) const { return face_begin[f + 1] - face_begin[f]; }

  // Appends a face over the given vertices with its per-corner attributes and
  // material slot. Returns the face index.
  uint32_t add_face(std::initializer_list<uint32_t> verts, std::initializer_list<glm::vec3> normals,
                    std::initializer_list<glm::vec2> uvs, uint32_t material = 0);

  // Memory held by the arrays, for accounting.
  size_t bytes() const;
};

// Checks array sizes and index ranges; returns an empty string when the mesh is
// consistent, else a description of the first problem.
std::string mesh_consistency_error(const Mesh& mesh);

}  // namespace kiln
