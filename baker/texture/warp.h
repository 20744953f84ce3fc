// Geometric warps by inverse mapping: every output pixel centre is mapped back
// to a position in the source, which is sampled (see sample.h).
#pragma once

#include <glm/glm.hpp>

#include "baker/texture/sample.h"
#include "baker/texture/texture.h"

namespace kiln {

struct TransformParams {
  float rotate = 0.0f;           // degrees, clockwise on screen (y down)
  glm::vec2 scale{1.0f, 1.0f};   // > 0; above 1 enlarges the content
  glm::vec2 offset{0.0f, 0.0f};  // texture units, moves the content right/down
  glm::vec2 centre{0.5f, 0.5f};  // texture units; fixed point of rotate and scale
  int width = 0;                 // output size; 0 keeps the input's
  int height = 0;
  Edges edges = Edges::wrap;
  SampleFilter filter = SampleFilter::bilinear;
};

// Rotates and scales the content about `centre`, then moves it by `offset`.
// Rotation and scale act in source pixels, so a rotation of a non-square
// texture does not shear. A different output size resamples the same area.
Texture transform_texture(const Texture& src, const TransformParams& p);

struct DistortParams {
  float amount = 8.0f;  // largest displacement, in source pixels
  Edges edges = Edges::wrap;
  SampleFilter filter = SampleFilter::bilinear;
};

// Each output pixel reads the source displaced by the map's R (x) and G (y):
// (stored - 32768) / 32768 * amount pixels, so stored 32768 (0.5 as to_unorm16
// writes it) is no displacement. The map is sampled bilinearly in texture
// coordinates with the same edge rule, so it may have any size; one of the
// source's size is read pixel for pixel.
Texture distort_texture(const Texture& src, const Texture& map, const DistortParams& p);

struct TwirlParams {
  float angle = 90.0f;           // degrees of rotation at the centre
  float radius = 0.5f;           // texture units of the smaller side
  glm::vec2 centre{0.5f, 0.5f};  // texture units
  Edges edges = Edges::wrap;
  SampleFilter filter = SampleFilter::bilinear;
};

// Rotates the content around `centre` by angle * (1 - r / radius)^2, falling
// smoothly to 0 at the radius; pixels at or beyond it keep their values exactly.
Texture twirl_texture(const Texture& src, const TwirlParams& p);

struct BulgeParams {
  float amount = 0.5f;           // -1..1: positive magnifies the middle, negative pinches
  float radius = 0.5f;           // texture units of the smaller side
  glm::vec2 centre{0.5f, 0.5f};  // texture units
  Edges edges = Edges::wrap;
  SampleFilter filter = SampleFilter::bilinear;
};

// A pixel at distance r < radius reads the source at distance
// r * (1 - amount * (1 - r / radius)^2) along the same direction, monotonic in r
// for |amount| <= 1; pixels at or beyond the radius keep their values exactly.
Texture bulge_texture(const Texture& src, const BulgeParams& p);

struct PasteParams {
  glm::vec2 position{0.5f, 0.5f};  // where the image's centre lands, background texture units
  glm::vec2 scale{1.0f, 1.0f};     // 1 keeps the image's pixel size
  float rotate = 0.0f;             // degrees, clockwise on screen
  bool wrap = false;               // the footprint continues across the background's edges
  SampleFilter filter = SampleFilter::bilinear;
};

// Blends the transformed image over the background in place: colour
// lerp(background, image, a) and alpha a + background_alpha * (1 - a), a being
// the image's alpha. The image is sampled with clamped edges; outside its
// footprint, and where a is 0, the background is left exactly as it was.
void paste_texture(Texture& background, const Texture& image, const PasteParams& p);

}  // namespace kiln
