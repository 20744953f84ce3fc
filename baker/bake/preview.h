// Turns exports' GeoBuffers and materials into glTF preview documents that
// show the geometry as each export's program made it.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include <limits>

#include <glm/glm.hpp>

#include "baker/graph/hash.h"
#include "baker/material/material.h"
#include "formats/gltf/gltf_writer.h"
#include "packer/geobuffer.h"

namespace kiln {

// One mesh export as the preview reads it.
struct PreviewSource {
  std::string name;     // export name: the glTF mesh and node name
  std::string program;  // the export's program, written to extras
  std::string op_id;    // the op whose mesh is exported, written to extras
  std::string op_hash;  // its hash (hex), written to extras
  const std::vector<GeoBuffer>* geobuffers = nullptr;
  std::vector<const Material*> materials;  // the export's slots; null: glTF's default
  // Whether the mesh had tangents of its own; only then are a GeoBuffer's
  // tangent values real (the packer writes placeholders otherwise).
  bool mesh_has_tangents = false;
};

// One export's preview mesh, converted from its GeoBuffers and encoded once:
// the export's own file and the scene both place it as it is.
struct PreviewMesh {
  // Its primitives' `materials` are the export's material slots they show
  // (-1: none, as for unshaded programs).
  std::shared_ptr<const GltfEncodedMesh> encoded;
  // Bounds of its positions (min > max when it has none).
  glm::vec3 bounds_min{std::numeric_limits<float>::max()};
  glm::vec3 bounds_max{std::numeric_limits<float>::lowest()};
};

// The glTF mesh of `source`, named after the export with its program and op
// in extras (see PreviewBuilder for what each program shows): one primitive
// per GeoBuffer with geometry, whose `material` is the export's slot it shows
// (-1: none). Throws std::runtime_error when a GeoBuffer lacks what its
// program must have (a position, a sprite's center).
GltfMesh preview_gltf_mesh(const PreviewSource& source);

// preview_gltf_mesh of `source`, encoded.
PreviewMesh encode_preview_mesh(const PreviewSource& source, const GltfWriteOptions& options);

// PNG bytes of every texture a preview may use, by content hash.
using PreviewImages = std::map<Hash128, std::vector<uint8_t>>;

// Collects exports into one glTF document: each export is one mesh on one
// root node, and materials and images are shared between exports that use
// the same ones. Per program:
// - static, dynamic: triangles with every attribute the GeoBuffer has,
//   decoded from its storage;
// - sprites, trees: each quad expanded as the shader would at rest, sprites
//   facing along their normal, trees upright facing their normal's
//   horizontal direction (+Z when it has none);
// - thicklines, outlines, finns: LINES, one segment per edge;
// - shadow: the closed triangle mesh (the light cap), without normals.
// Tangents are written when a primitive's material has a normal map: the
// GeoBuffer's own when the mesh had tangents, else computed by MikkTSpace
// from the preview's vertices. Line primitives, which have no UVs, use a
// factors-only copy of a textured material ("<name>_lines").
class PreviewBuilder {
 public:
  // `images` must hold every texture of the materials added; it must outlive
  // the builder.
  PreviewBuilder(std::string scene_name, const PreviewImages& images);

  // Adds one export, showing `mesh` (encode_preview_mesh of `source`).
  void add(const PreviewSource& source, const PreviewMesh& mesh);

  const GltfDocument& document() const { return doc_; }

  // Bounds of every position added so far (min > max while there is none).
  glm::vec3 bounds_min() const { return lo_; }
  glm::vec3 bounds_max() const { return hi_; }

 private:
  int material_for(const Material* m, bool lines);
  int image_for(const MaterialTexture& t, const std::string& material, const char* slot);

  GltfDocument doc_;
  const PreviewImages& images_;
  std::map<std::pair<const Material*, bool>, int> materials_;
  std::map<Hash128, int> image_index_;
  glm::vec3 lo_;
  glm::vec3 hi_;
};

}  // namespace kiln
