// Lighting of flat textures by tangent-space normal maps (glTF convention:
// +X right, +Y towards the top of the image, +Z out of the surface).
#pragma once

#include <glm/glm.hpp>

#include "baker/texture/texture.h"

namespace kiln {

enum class LightType { point, spot, directional };

// Positions are in texture units: x from the left edge (0) to the right (1),
// y from the bottom edge (0) to the top (1), z above the surface in the same
// units. Colours are sRGB-encoded; the shading itself is done in linear light.
struct Light {
  LightType type = LightType::directional;
  glm::vec3 position{0.5f, 0.5f, 1.0f};    // point and spot
  glm::vec3 direction{0.0f, 0.0f, -1.0f};  // the way the light travels: directional, spot
  glm::vec3 color{1.0f};
  glm::vec3 ambient{0.0f};
  float cone_angle = 30.0f;  // spot: half angle of the cone, degrees
  float softness = 0.2f;     // spot: fraction of the cone over which it fades out
};

// Blinn-Phong highlight, seen from straight above the texture.
struct Specular {
  glm::vec3 color{0.0f};  // sRGB-encoded; black disables the highlight
  float power = 32.0f;
};

// Lambert diffuse of a white surface: ambient + color * max(0, N.L) (times the
// spot falloff), sRGB-encoded, alpha 1. Size of the normal map.
Texture light_normals(const Texture& normals, const Light& light);

// `albedo` (sRGB colour map) lit like light_normals plus the Blinn-Phong
// highlight; keeps albedo's alpha. In place; both textures must have one size.
void bump_texture(Texture& albedo, const Texture& normals, const Light& light,
                  const Specular& spec);

// sRGB transfer functions on [0, 1].
float srgb_to_linear(float v);
float linear_to_srgb(float v);

}  // namespace kiln
