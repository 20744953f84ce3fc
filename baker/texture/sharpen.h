// Unsharp masking.
#pragma once

#include "baker/texture/blur.h"
#include "baker/texture/texture.h"

namespace kiln {

struct SharpenParams {
  float amount = 1.0f;  // 0 leaves the texture unchanged
  float radius = 2.0f;  // of the blurred copy, pixels (3 box passes)
  Edges edges = Edges::wrap;
};

// In place: v + amount * (v - blurred v) on the colour channels, rounded to
// nearest and clamped; alpha is kept. Amount 0 or radius 0 is the identity, and
// a constant texture stays constant.
void sharpen_texture(Texture& tex, const SharpenParams& p);

}  // namespace kiln
