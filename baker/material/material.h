// The material value: glTF's metallic-roughness model. Textures are shared,
// never copied; each carries the content hash of the op that made it so that
// writers can store a texture used twice only once.
#pragma once

#include <array>
#include <memory>
#include <string>

#include <glm/glm.hpp>

#include "baker/graph/hash.h"
#include "baker/texture/texture.h"

namespace kiln {

struct MaterialTexture {
  std::shared_ptr<const Texture> texture;  // null when the slot is unused
  Hash128 hash;                            // content hash of the producing op
  explicit operator bool() const { return texture != nullptr; }
};

struct Material {
  std::string name;  // the op id
  glm::vec4 base_color_factor{1.0f};  // linear RGB (glTF's baseColorFactor), alpha
  float metallic_factor = 0.0f;
  float roughness_factor = 1.0f;
  glm::vec3 emissive_factor{0.0f};
  float normal_scale = 1.0f;
  float occlusion_strength = 1.0f;
  bool double_sided = false;
  // How alpha applies, as glTF's alphaMode. Auto is blend when the base
  // colour factor's or texture's alpha is ever below 1, else opaque.
  enum class AlphaMode { auto_, opaque, mask, blend };
  AlphaMode alpha_mode = AlphaMode::auto_;
  float alpha_cutoff = 0.5f;  // mask only: alpha below it is cut away

  MaterialTexture base_color;          // sRGB colour
  MaterialTexture metallic_roughness;  // linear: G roughness, B metallic (glTF)
  MaterialTexture normal;              // linear tangent-space normal map
  MaterialTexture occlusion;           // linear: R occlusion
  MaterialTexture emissive;            // sRGB colour

  size_t bytes() const { return sizeof(Material); }
};

// A texture slot of a material by the name of its op input.
struct MaterialSlot {
  const char* name;
  const MaterialTexture* texture;
};

// Every texture slot of `m`, used or not, in the order of the material op's inputs.
std::array<MaterialSlot, 5> texture_slots(const Material& m);

// The lowest and highest alpha of the base colour as a renderer sees it: the
// factor's alpha times each texel's alpha at 8 bits (as previews and packs
// store it), or the factor's alone without a texture.
struct AlphaRange {
  float lowest = 1.0f;
  float highest = 1.0f;
};
AlphaRange base_color_alpha_range(const Material& m);

// The alpha mode with auto resolved: blend when the base colour's alpha
// (base_color_alpha_range) is ever below 1, else opaque.
Material::AlphaMode resolved_alpha_mode(const Material& m);

// glTF's name of a resolved mode: "OPAQUE", "MASK" or "BLEND".
const char* alpha_mode_name(Material::AlphaMode mode);

}  // namespace kiln
