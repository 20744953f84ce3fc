// Textures that tests build their cases from.
#pragma once

#include <cstdint>
#include <random>

#include "baker/texture/texture.h"

namespace kiln::test {

// A w x h texture of uniformly random channels, the same for the same seed.
inline Texture random_texture(int w, int h, uint32_t seed) {
  Texture t(w, h);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> dist(0, 65535);
  for (uint16_t& v : t.rgba) v = uint16_t(dist(rng));
  return t;
}

}  // namespace kiln::test
