// The mesh-preparation programs and the options an export passes them. One
// entry point turns a mesh into the GeoBuffers of the export's program.
#pragma once

#include <string>
#include <vector>

#include "baker/mesh/mesh.h"
#include "packer/geobuffer.h"

namespace kiln {

// Storage of vertex attributes (static and dynamic programs; the others use
// float32 throughout).
enum class PositionStorage { float32, unorm16 };      // unorm16: Unorm16x4 + PositionDecode
enum class NormalStorage { float32, oct16, snorm8 };  // tangents: float32 or Snorm8x4 otherwise
enum class UvStorage { float32, float16 };
enum class ColorStorage { float32, unorm8 };

// Where sprites and trees put their quads.
enum class SpriteSource { vertices, faces };  // faces: one quad per face centre

struct ProgramOptions {
  std::string program = "static";  // one of known_programs() (baker/graph/graph.h)
  // Vertex attributes of static and dynamic, in this order in the vertex:
  // "position" (required) then any of "normal", "tangent", "uv0", "uv1", "color0".
  // A missing normal is computed flat, missing UVs and tangents are zero,
  // a missing colour is opaque white.
  std::vector<std::string> attributes = {"position", "normal", "uv0"};
  PositionStorage position = PositionStorage::float32;
  NormalStorage normal = NormalStorage::float32;
  UvStorage uv = UvStorage::float32;
  ColorStorage color = ColorStorage::float32;
  SpriteSource sprite_source = SpriteSource::vertices;
  float sprite_size = 1.0f;  // quad side, in mesh units
};

// The GeoBuffers of `mesh` under options.program. Throws std::runtime_error
// with a message fit for the user (it is prefixed with the export's name)
// when the mesh cannot go through the program, e.g. `shadow` on an open mesh.
std::vector<GeoBuffer> build_program(const Mesh& mesh, const ProgramOptions& options);

}  // namespace kiln
