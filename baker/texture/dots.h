// Random round dots on a background, tiling seamlessly.
#pragma once

#include <cstdint>

#include <glm/glm.hpp>

#include "baker/texture/texture.h"

namespace kiln {

struct DotsParams {
  int width = 256;
  int height = 256;
  int count = 64;
  uint32_t seed = 0;
  // Radii as fractions of the texture's smaller side, drawn uniformly between
  // the two; 0 < radius_min <= radius_max.
  float radius_min = 0.02f;
  float radius_max = 0.05f;
  float softness = 0.2f;  // fraction of the radius over which a dot fades out
  glm::vec4 background{0.0f, 0.0f, 0.0f, 1.0f};
  glm::vec4 color{1.0f};
};

// A width x height texture of lerp(background, color, coverage), coverage the
// largest of the dots' at each pixel centre. Dots wrap around the borders, so
// the texture tiles. Positions and radii depend only on the seed and count;
// each pixel looks only at the dots in its grid cell.
Texture dots_texture(const DotsParams& p);

}  // namespace kiln
