// Removing elements from a Mesh while keeping every attribute array and the
// creases in sync.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "baker/mesh/mesh.h"
#include "baker/mesh/mesh_ids.h"

namespace kiln {

// Old index -> new index for each vertex, face and corner; kInvalid for a
// dropped element. Kept elements keep their relative order.
struct IDRemap {
  std::vector<uint32_t> vertex;
  std::vector<uint32_t> face;
  std::vector<uint32_t> corner;
};

// Drops the corners flagged 1 in `drop_corners` (per corner, or empty) from
// their faces, then the faces flagged 1 in `drop_faces` (per face, or empty),
// faces left with fewer than 3 corners and degenerate faces (is_degenerate_face),
// then every vertex no remaining face uses. Per-corner, per-face and
// per-vertex attributes follow their elements; creases on a dropped vertex are
// dropped. Topology changes: rebuild any Adjacency.
IDRemap compact_mesh(Mesh& mesh, std::span<const uint8_t> drop_faces = {},
                     std::span<const uint8_t> drop_corners = {});

}  // namespace kiln
