// Writes glTF 2.0 previews, as one `.glb` or as `.gltf` + `.bin` + PNG files,
// from plain arrays: any number of meshes (triangle and line primitives),
// each on its own root node, with PBR metallic-roughness materials, and
// optionally KHR_draco_mesh_compression or KHR_mesh_quantization.
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

namespace kiln {

struct GltfImage {
  std::string name;          // image name; `.gltf` output writes it as <stem>_<name>.png
  std::vector<uint8_t> png;  // encoded PNG bytes
};

enum class GltfAlphaMode { opaque, mask, blend };

struct GltfMaterial {
  std::string name;
  glm::vec4 base_color_factor{1.0f};
  float metallic_factor = 0.0f;
  float roughness_factor = 1.0f;
  glm::vec3 emissive_factor{0.0f};
  float normal_scale = 1.0f;
  float occlusion_strength = 1.0f;
  bool double_sided = false;
  GltfAlphaMode alpha_mode = GltfAlphaMode::opaque;
  float alpha_cutoff = 0.5f;  // written only for mask
  // Indices into GltfDocument::images, -1 when unused. Each used image becomes
  // one glTF texture with a linear/mipmapped, repeat-wrapped sampler.
  int base_color_image = -1;  // sRGB
  int metallic_roughness_image = -1;
  int normal_image = -1;
  int occlusion_image = -1;
  int emissive_image = -1;  // sRGB
};

enum class GltfMode { triangles, lines };

// One primitive. Positions are required; every other attribute is empty or
// has one value per position.
struct GltfPrimitive {
  GltfMode mode = GltfMode::triangles;
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;   // written normalised; a zero normal becomes +Z
  std::vector<glm::vec4> tangents;  // xyz unit tangent, w = +1 or -1
  std::vector<glm::vec2> uv0;
  std::vector<glm::vec2> uv1;
  std::vector<glm::vec4> colors;  // COLOR_0, linear RGBA
  // A triangle list (3 per triangle) or a line list (2 per line). Written as
  // 16-bit when every index is below 65535 (65535 is the 16-bit
  // primitive-restart value, which glTF forbids), else 32-bit.
  std::vector<uint32_t> indices;
  int material = -1;  // index into GltfDocument::materials, -1: glTF's default
};

struct GltfEncodedMesh;

struct GltfMesh {
  GltfMesh(std::string mesh_name = {}, std::vector<GltfPrimitive> mesh_primitives = {},
           nlohmann::json mesh_extras = nullptr)
      : name(std::move(mesh_name)),
        primitives(std::move(mesh_primitives)),
        extras(std::move(mesh_extras)) {}

  std::string name;
  std::vector<GltfPrimitive> primitives;
  nlohmann::json extras;  // written as the mesh's `extras` unless null
  // Set instead of `primitives`: a mesh encode_gltf_mesh encoded before,
  // placed as it is, with the material of each of its primitives in this
  // document (-1: glTF's default). A mesh shown in several files is so
  // converted and compressed once.
  std::shared_ptr<const GltfEncodedMesh> encoded;
  std::vector<int> encoded_materials;
};

struct GltfNode {
  std::string name;
  int mesh = -1;  // index into GltfDocument::meshes, -1: an empty node
  nlohmann::json extras;
};

// The one scene of a file: every node is a root node of it.
struct GltfDocument {
  std::string scene_name;
  std::vector<GltfNode> nodes;
  std::vector<GltfMesh> meshes;
  std::vector<GltfMaterial> materials;
  std::vector<GltfImage> images;
};

struct GltfWriteOptions {
  // KHR_draco_mesh_compression on every triangle primitive, with Draco's
  // encoder (positions 14 bits, normals and tangents 10, UVs 12, colours 8);
  // line primitives, which Draco does not take, stay plain. Accessor counts
  // and POSITION bounds are those of the decoded data.
  bool draco = false;
  // KHR_mesh_quantization: positions as unsigned 16-bit integers with the
  // dequantisation (one uniform scale and an offset per mesh, so normals
  // stay right) on the mesh's node, normals and tangents as normalised
  // 16-bit, UVs in [0, 1] as normalised unsigned 16-bit (others stay float),
  // colours as normalised unsigned 8-bit. Triangle primitives that Draco
  // compresses keep Draco's own quantisation.
  bool quantize = false;
};

// One mesh's primitives as glTF stores them, attributes converted and Draco
// run, independent of any document: indices are local (primitives into
// `accessors`, accessors into `views`, views' byteOffset into `bytes`, each
// view 4-byte aligned) and are offset where a document places the mesh.
struct GltfEncodedMesh {
  nlohmann::json primitives = nlohmann::json::array();  // without "material"
  nlohmann::json accessors = nlohmann::json::array();
  nlohmann::json views = nlohmann::json::array();
  std::vector<uint8_t> bytes;
  std::vector<int> materials;  // per primitive, as the source mesh gave them
  // KHR_mesh_quantization's grid, which the node showing the mesh undoes;
  // null when the mesh is not quantised.
  nlohmann::json node_translation;
  nlohmann::json node_scale;
  bool draco = false;  // some primitive is KHR_draco_mesh_compression

  // How primitive `k` draws: triangles or lines.
  GltfMode mode(size_t k) const;
};

// Encodes `mesh.primitives` (primitives without an index are left out) as
// build_glb would, checking materials against `material_count`. Throws as
// build_glb does.
GltfEncodedMesh encode_gltf_mesh(const GltfMesh& mesh, size_t material_count,
                                 const GltfWriteOptions& options = {});

// A file of `.gltf` output: a name relative to the .gltf file, and its bytes.
struct GltfFile {
  std::string name;
  std::vector<uint8_t> bytes;
};

// Serialises the document as GLB bytes (asset generator "kiln").
// Deterministic: the same document and options give the same bytes.
// Primitives without an index are left out, and meshes left without a
// primitive are not written (their nodes stay empty). Throws
// std::runtime_error when the document is inconsistent (attribute counts,
// indices out of range or not a whole number of triangles or lines, a
// dangling mesh, material or image index, an empty image, non-finite
// positions) or Draco fails.
std::vector<uint8_t> build_glb(const GltfDocument& document, const GltfWriteOptions& options = {});

// The same model as `.gltf` JSON that references `<stem>.bin` and one
// `<stem>_<image name>.png` per image: the .gltf file first (`<stem>.gltf`),
// then the .bin (absent when there is no binary data), then the images.
// Image names must be unique and from [A-Za-z0-9_.-]; else it throws.
std::vector<GltfFile> build_gltf(const GltfDocument& document, const std::string& stem,
                                 const GltfWriteOptions& options = {});

}  // namespace kiln
