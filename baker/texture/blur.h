// Separable blur by iterated box filters.
#pragma once

#include "baker/texture/edges.h"
#include "baker/texture/texture.h"

namespace kiln {

struct BlurParams {
  float radius_x = 2.0f;  // pixels; a box covers 2 * radius + 1 pixels
  float radius_y = 2.0f;
  int passes = 3;  // box filters per axis: 1 box, 2 triangle, 3 close to Gaussian
  Edges edges = Edges::wrap;
};

// Blurs every channel in place, horizontally then vertically. A fractional
// radius gives the two outermost taps a partial weight. The cost per pixel does
// not depend on the radius. Passes carry 5 fractional bits; each axis is
// rounded to 16 bits once, after all its passes. Radius 0 leaves an axis
// untouched; radii above 256 are taken as 256. Radii must be >= 0, passes >= 1.
void blur_texture(Texture& tex, const BlurParams& p);

}  // namespace kiln
