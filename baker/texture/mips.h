// Mip chains: each level half the size of the one above, box filtered.
#pragma once

#include <vector>

#include "baker/texture/texture.h"

namespace kiln {

// Level 0 is `base`; each next level is max(1, w / 2) x max(1, h / 2), down to
// 1x1, each texel the mean of the (up to 2x2) texels above it. With `srgb`,
// R, G, B are averaged in linear light (exact sRGB transfer functions); alpha
// is always averaged as stored. Deterministic for any thread count.
std::vector<Texture> mip_chain(const Texture& base, bool srgb);

// One box-filtered level below `src`, as in mip_chain.
Texture mip_down(const Texture& src, bool srgb);

}  // namespace kiln
