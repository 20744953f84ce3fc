// The `static` and `dynamic` mesh-preparation programs.
#pragma once

#include <vector>

#include "baker/mesh/mesh.h"
#include "packer/geobuffer.h"
#include "packer/programs.h"

namespace kiln {

// Triangulates `mesh` (triangulate_face), writes each corner in the layout of
// vertex_attributes(options, mesh) with options' storage (packer/vertex_layout.h),
// deduplicates vertices on those quantised bytes, orders them for the vertex
// cache and vertex fetch (meshoptimizer), and returns one GeoBuffer per
// material slot that has faces, in slot order. 16-bit indices up to 65535
// vertices, else 32-bit. Bounds are those of the stored (decoded) positions;
// unorm16 positions decode through GeoBuffer::position_decode (the slot's
// bounding box). Throws std::runtime_error for an inconsistent mesh or a bad
// attribute list ("position" is required).
std::vector<GeoBuffer> build_static(const Mesh& mesh, const ProgramOptions& options);

// build_static with default ProgramOptions (every attribute the mesh has,
// compact storage).
std::vector<GeoBuffer> build_static(const Mesh& mesh);

// As build_static, for meshes rewritten every frame: program "dynamic",
// GeoBuffer::dynamic set, the vertex buffer holds positions only and a stream
// named "attributes" holds the other attributes of the same vertices (absent
// when there are none). Deduplication, vertex cache and fetch order see both.
std::vector<GeoBuffer> build_dynamic(const Mesh& mesh, const ProgramOptions& options);

}  // namespace kiln
