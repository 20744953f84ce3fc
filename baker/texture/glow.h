// A soft glow: a bright spot falling off from a centre to a background colour.
#pragma once

#include <glm/glm.hpp>

#include "baker/texture/texture.h"

namespace kiln {

// The outline of the glow's falloff.
enum class GlowShape {
  ellipse,  // distance sqrt((dx / rx)^2 + (dy / ry)^2)
  rect      // distance max(|dx| / rx, |dy| / ry)
};

struct GlowParams {
  int width = 256;
  int height = 256;
  glm::vec2 center{0.5f, 0.5f};  // texture coordinates, [0, 1]
  glm::vec2 radii{0.5f, 0.5f};   // fractions of the width and height; must be > 0
  float power = 1.0f;            // falloff exponent; above 1 narrows the peak
  GlowShape shape = GlowShape::ellipse;
  glm::vec4 background{0.0f, 0.0f, 0.0f, 1.0f};
  glm::vec4 color{1.0f};
};

// A width x height texture of lerp(background, color, (1 - d)^power), d the
// shape's distance from the centre in radii (clamped to 1), at pixel centres.
// Does not tile: the glow is clipped at the borders.
Texture glow_texture(const GlowParams& p);

}  // namespace kiln
