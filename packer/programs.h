// The mesh-preparation programs and the options an export passes them. One
// entry point turns a mesh into the GeoBuffers of the export's program.
#pragma once

#include <string>
#include <vector>

#include "baker/mesh/mesh.h"
#include "packer/geobuffer.h"

namespace kiln {

// Storage of vertex attributes (static and dynamic programs; the others use
// float32 throughout). The defaults are the compact ones; tangents follow the
// normals: Float32x4 with float32 normals, else Snorm8x4.
enum class PositionStorage { float32, unorm16 };  // unorm16: Unorm16x4 + PositionDecode
enum class NormalStorage { float32, oct16, snorm8 };
enum class UvStorage { float32, float16 };
enum class ColorStorage { float32, unorm8 };

// Where sprites and trees put their quads.
enum class SpriteSource { vertices, faces };  // faces: one quad per face centre

struct ProgramOptions {
  std::string program = "static";  // one of known_programs() (baker/graph/graph.h)
  // Vertex attributes of static and dynamic, in this order in the vertex:
  // "position" (required) then any of kSurfaceAttributes (surface_attributes.h).
  // Empty: every attribute the mesh carries (vertex_attributes below).
  // A missing normal is computed flat, missing UVs and tangents are zero,
  // a missing colour is opaque white.
  std::vector<std::string> attributes;
  PositionStorage position = PositionStorage::unorm16;
  NormalStorage normal = NormalStorage::oct16;
  UvStorage uv = UvStorage::float16;
  ColorStorage color = ColorStorage::unorm8;
  SpriteSource sprite_source = SpriteSource::vertices;
  float sprite_size = 1.0f;  // quad side, in mesh units
};

// Every attribute stored as float32 (the export setting "precision": "float32").
void use_float32_storage(ProgramOptions& options);

// The attributes a static or dynamic GeoBuffer of `mesh` stores:
// options.attributes, or when that is empty position and normal (flat when
// the mesh has none) followed by whichever of tangent, uv0, uv1 and color0
// the mesh has.
std::vector<std::string> vertex_attributes(const ProgramOptions& options, const Mesh& mesh);

// The GeoBuffers of `mesh` under options.program. Throws std::runtime_error
// with a message fit for the user (it is prefixed with the export's name)
// when the mesh cannot go through the program, e.g. `shadow` on an open mesh.
std::vector<GeoBuffer> build_program(const Mesh& mesh, const ProgramOptions& options);

}  // namespace kiln
