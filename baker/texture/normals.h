// Tangent-space normal maps from height maps.
#pragma once

#include "baker/texture/edges.h"
#include "baker/texture/texture.h"

namespace kiln {

// Which stored values of the height map are the height.
enum class HeightSource {
  luminance,  // Rec. 709 weights of the stored RGB
  red         // the red channel alone
};

struct NormalParams {
  float strength = 8.0f;  // slope scale: height (0..1) per pixel times strength
  HeightSource source = HeightSource::luminance;
  Edges edges = Edges::wrap;  // wrap: a tiling height map gives a tiling normal map
};

// A normal map of the height map's size in the glTF convention: +X right,
// +Y towards the top of the image, +Z out of the surface, each component
// stored as n * 0.5 + 0.5 (linear data), alpha 1. Slopes are central
// differences, so a surface rising to the right leans its normals to -X.
Texture height_to_normals(const Texture& height, const NormalParams& p);

}  // namespace kiln
