// Extrusion of face regions.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "baker/mesh/mesh.h"

namespace kiln {

struct ExtrudeOptions {
  float distance = 0.25f;
  // Zero: each region moves along its own average normal (area-weighted);
  // else every region moves along this direction (normalised).
  glm::vec3 direction = glm::vec3(0.0f);
  int segments = 1;    // rings of side quads along the extrusion
  float inset = 0.0f;  // in [0, 1): first shrink the cap towards its centre in place, adding a ring
  float scale = 1.0f;  // the cap's size at the end, about its centre, reached linearly
};

// The most segments extrude_faces accepts.
constexpr int kMaxExtrudeSegments = 256;

// Extrudes the faces with a non-zero face_mask entry. Selected faces sharing
// an edge form a region that moves as one: its boundary edges (shared with an
// unselected face, or open) get walls of `segments` quads (one more with
// inset), its inner vertices move without walls. The cap keeps its corner
// attributes; walls take UVs and colours from the cap corners above them,
// flat normals and the cap face's material. Afterwards exactly the caps are
// selected. Tangents are dropped; creases on edges that no longer exist are
// dropped. Returns the number of wall faces added.
size_t extrude_faces(Mesh& mesh, const std::vector<uint8_t>& face_mask,
                     const ExtrudeOptions& options);

}  // namespace kiln
