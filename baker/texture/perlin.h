// Seamlessly tiling gradient noise (improved-Perlin style) and the texture
// generator built on it.
#pragma once

#include <cstdint>

#include <glm/glm.hpp>

#include "baker/texture/texture.h"

namespace kiln {

// How the summed octaves n (about [-1, 1]) become the value in [0, 1] that
// picks between the two colours (clamped, then raised to gamma).
enum class PerlinMode {
  norm,    // 0.5 + 0.5 * amplify * n
  abs,     // |amplify * n|
  sin,     // 0.5 + 0.5 * sin(pi * amplify * n)
  abs_sin  // |sin(pi * amplify * n)|
};

struct PerlinParams {
  int width = 256;
  int height = 256;
  int frequency = 4;  // noise cells per side at the first octave
  int octaves = 4;
  float persistence = 0.5f;  // amplitude factor from one octave to the next
  uint32_t seed = 0;
  PerlinMode mode = PerlinMode::norm;
  float amplify = 1.0f;
  float gamma = 1.0f;  // exponent applied to the value; > 1 darkens
  glm::vec4 color_a{0.0f, 0.0f, 0.0f, 1.0f};
  glm::vec4 color_b{1.0f};
};

// Gradient noise at (x, y) in lattice units on a lattice that repeats every
// `period` cells along both axes. Zero at lattice points, within [-1, 1].
double perlin_noise(double x, double y, int period, uint32_t seed);

// Sum of `octaves` noise layers over the unit square, octave o having
// frequency * 2^o cells per side (so it tiles) and amplitude persistence^o,
// divided by the root of the summed squared amplitudes: as much contrast as
// one octave, rarely beyond [-1, 1]. Requires octaves >= 1.
double perlin_fbm(double u, double v, int frequency, int octaves, double persistence,
                  uint32_t seed);

// Maps an fBm value n in [-1, 1] to [0, 1] by mode, amplify and gamma.
double perlin_shape(double n, PerlinMode mode, double amplify, double gamma);

// A width x height texture of lerp(color_a, color_b, shaped fBm), sampled at
// pixel centres. Deterministic for given parameters; tiles seamlessly.
Texture perlin_texture(const PerlinParams& p);

}  // namespace kiln
