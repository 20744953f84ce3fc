// Two-colour gradients: linear, radial, gaussian and sine waves.
#pragma once

#include <glm/glm.hpp>

#include "baker/texture/texture.h"

namespace kiln {

// How a pixel's position becomes the value in [0, 1] that picks between the colours.
enum class GradientMode {
  linear,    // 0 to 1 across the texture along the angle
  radial,    // 0 at the centre, 1 at distance 0.5 (the edge midpoints) and beyond
  gaussian,  // a bell: 1 on the line through the centre across the angle, 0 far off
  sine       // 0.5 + 0.5 sin: a wave along the angle, tiling the texture
};

struct GradientParams {
  int width = 256;
  int height = 256;
  GradientMode mode = GradientMode::linear;
  float angle = 0.0f;   // degrees; 0 runs left to right, 90 top to bottom
  int repeat = 4;       // sine: waves across the texture
  float sigma = 0.15f;  // gaussian: standard deviation as a fraction of the texture
  glm::vec4 color_a{0.0f, 0.0f, 0.0f, 1.0f};
  glm::vec4 color_b{1.0f};
};

// The gradient value at texture coordinates (u, v) in [0, 1]. The sine wave has
// round(repeat cos angle) periods across x and round(repeat sin angle) across y,
// whole numbers so that it tiles (the angle is snapped to them).
double gradient_value(const GradientParams& p, double u, double v);

// A width x height texture of lerp(color_a, color_b, gradient value), sampled at
// pixel centres.
Texture gradient_texture(const GradientParams& p);

}  // namespace kiln
