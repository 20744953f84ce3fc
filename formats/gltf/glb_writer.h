// Writes binary glTF 2.0 (`.glb`) previews from plain arrays.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace kiln {

struct GltfImage {
  std::vector<uint8_t> png;  // encoded PNG bytes
};

struct GltfMaterial {
  std::string name;
  glm::vec4 base_color_factor{1.0f};
  float metallic_factor = 0.0f;
  float roughness_factor = 1.0f;
  glm::vec3 emissive_factor{0.0f};
  float normal_scale = 1.0f;
  float occlusion_strength = 1.0f;
  bool double_sided = false;
  // Indices into GltfScene::images, -1 when unused. Each used image becomes
  // one glTF texture with a linear/mipmapped, repeat-wrapped sampler.
  int base_color_image = -1;
  int metallic_roughness_image = -1;
  int normal_image = -1;
  int occlusion_image = -1;
  int emissive_image = -1;
};

// One triangle-list primitive; positions are required, normals and UVs may
// be empty (else one per position).
struct GltfPrimitive {
  std::vector<glm::vec3> positions;
  std::vector<glm::vec3> normals;
  std::vector<glm::vec2> uv0;
  // Triangle list. Written as 16-bit when every index is below 65535 (65535 is
  // the 16-bit primitive-restart value, which glTF forbids), else 32-bit.
  std::vector<uint32_t> indices;
  int material = -1;  // index into GltfScene::materials
};

struct GltfScene {
  std::string name;  // mesh and node name
  std::vector<GltfPrimitive> primitives;
  std::vector<GltfMaterial> materials;
  std::vector<GltfImage> images;
};

// Serialises the scene as GLB bytes (one mesh, one node, one scene, asset
// generator "kiln"). Deterministic: the same scene gives the same bytes.
// Primitives without a triangle are left out; a scene with none still gives a
// valid file (a node without a mesh). Normals are written normalised.
// Throws std::runtime_error when the scene is inconsistent (attribute counts,
// indices out of range, a non-multiple-of-3 index count, a dangling material
// or image index, an empty image, non-finite positions).
std::vector<uint8_t> build_glb(const GltfScene& scene);

// build_glb, then an atomic write.
void write_glb(const std::filesystem::path& path, const GltfScene& scene);

}  // namespace kiln
