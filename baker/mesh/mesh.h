// The mesh value: flat arrays. Positions are shared per vertex; faces are
// ranges of one corner array (any degree >= 3); normals, tangents, UVs and
// colours are stored per corner (face-varying), so seams cost nothing in the
// topology. Every attribute array is either empty (absent) or has exactly one
// entry per element of its domain; mesh_consistency_error checks that.
#pragma once

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace kiln {

// A crease on the edge between vertices a < b; weight 0 is smooth, 10 is
// infinitely sharp (OpenSubdiv's convention).
struct EdgeCrease {
  uint32_t a = 0;
  uint32_t b = 0;
  float weight = 0.0f;
};

struct Mesh {
  // Per vertex.
  std::vector<glm::vec3> positions;
  std::vector<uint8_t> vertex_selected;  // 1 = selected

  // Face f owns corners [face_begin[f], face_begin[f + 1]); face_begin has
  // face_count() + 1 entries (a single 0 for an empty mesh). Corners run
  // counter-clockwise seen from the front.
  std::vector<uint32_t> face_begin{0};
  // Per corner: the vertex it sits on. Corner c is also the half-edge from
  // its vertex to the next corner's vertex in the same face.
  std::vector<uint32_t> corner_vertex;

  // Per corner attributes.
  std::vector<glm::vec3> corner_normal;
  std::vector<glm::vec4> corner_tangent;  // xyz unit tangent, w = +-1 bitangent sign (glTF)
  std::vector<glm::vec2> corner_uv0;
  std::vector<glm::vec2> corner_uv1;
  std::vector<glm::vec4> corner_color;  // linear RGBA

  // Per face.
  std::vector<uint32_t> face_material;  // slot into an export's "materials"; always present
  std::vector<uint8_t> face_selected;   // 1 = selected

  // Per edge: creases, sorted by (a, b) with a < b, unique; edges not listed
  // have weight 0.
  std::vector<EdgeCrease> creases;

  size_t vertex_count() const { return positions.size(); }
  size_t face_count() const { return face_begin.size() - 1; }
  size_t corner_count() const { return corner_vertex.size(); }
  uint32_t face_size(size_t f) const { return face_begin[f + 1] - face_begin[f]; }

  // Appends a face over the given vertices with its per-corner attributes and
  // material slot. `normals` and `uvs` may be empty when the mesh has no such
  // attribute. Returns the face index.
  uint32_t add_face(std::initializer_list<uint32_t> verts, std::initializer_list<glm::vec3> normals,
                    std::initializer_list<glm::vec2> uvs, uint32_t material = 0);

  // Memory held by the arrays, for accounting.
  size_t bytes() const;
};

// Checks array sizes and index ranges; returns an empty string when the mesh is
// consistent, else a description of the first problem.
std::string mesh_consistency_error(const Mesh& mesh);

}  // namespace kiln
