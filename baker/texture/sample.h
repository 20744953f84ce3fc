// Sampling a texture at continuous positions, shared by the ops that move
// pixels around (transform, distort, twirl, bulge, paste).
//
// Coordinates are in source pixels with pixel (i, j) covering [i, i + 1) x
// [j, j + 1), so its centre is (i + 0.5, j + 0.5); texture units u in [0, 1]
// map to u * width. Sampling exactly at a pixel centre returns that pixel's
// stored value for both filters, so inverse mappings that land on centres are
// lossless. Values come back in [0, 1] (from_unorm16 units); round them with
// to_unorm16.
#pragma once

#include <string>

#include <glm/glm.hpp>

#include "baker/texture/edges.h"
#include "baker/texture/texture.h"

namespace kiln {

enum class SampleFilter {
  nearest,  // the pixel containing the position
  bilinear  // the four pixels whose centres surround the position, weighted by distance
};

// Parses "nearest"/"bilinear"; false for any other name.
bool parse_sample_filter(const std::string& name, SampleFilter& out);

// RGBA at pixel position (x, y), as described above. The texture must not be
// empty. Non-finite positions read pixel (0, 0).
glm::vec4 sample_texture(const Texture& tex, double x, double y, SampleFilter filter, Edges edges);

// Stores a sampled value (in [0, 1], clamped) into a pixel, rounding to nearest.
inline void store_sample(uint16_t* px, const glm::vec4& v) {
  px[0] = to_unorm16(v.r);
  px[1] = to_unorm16(v.g);
  px[2] = to_unorm16(v.b);
  px[3] = to_unorm16(v.a);
}

}  // namespace kiln
