// Brick walls in running bond, tiling seamlessly.
#pragma once

#include <cstdint>

#include <glm/glm.hpp>

#include "baker/texture/texture.h"

namespace kiln {

struct BricksParams {
  int width = 256;
  int height = 256;
  int count_x = 4;         // bricks per row across the texture
  int count_y = 8;         // rows down the texture; even when offset is not 0
  float joint = 0.1f;      // mortar width as a fraction of the brick height
  float offset = 0.5f;     // odd rows shift right by this fraction of a brick
  float variation = 0.1f;  // each brick's RGB scaled by 1 + variation * [-1, 1]
  uint32_t seed = 0;
  glm::vec4 brick_color{0.6f, 0.25f, 0.18f, 1.0f};
  glm::vec4 joint_color{0.75f, 0.73f, 0.7f, 1.0f};
};

// A width x height texture of bricks at pixel centres. Row lines lie at
// y = k * height / count_y, each joint centred on its line. Odd rows shift by
// offset bricks, so it tiles when count_y is even or offset is 0 (the caller
// checks). Every brick's colour variation comes from a hash of its column,
// row and the seed.
Texture bricks_texture(const BricksParams& p);

}  // namespace kiln
