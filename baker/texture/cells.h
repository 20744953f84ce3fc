// Cellular (Worley / Voronoi) patterns on a torus, tiling seamlessly.
#pragma once

#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "baker/texture/texture.h"

namespace kiln {

// What each pixel's value is, from the distances F1 and F2 to its nearest and
// second-nearest feature points (in units of the mean point spacing).
enum class CellsMode {
  f1,     // F1: 0 at the points, rising towards the cell borders
  f2,     // F2 / 1.5
  f2_f1,  // F2 - F1: 0 on the cell borders
  cell    // one random value per cell (a flat Voronoi mosaic)
};

struct CellsParams {
  int width = 256;
  int height = 256;
  int points = 32;
  uint32_t seed = 0;
  // Fraction of the texture height; candidates closer to an accepted point are
  // drawn again, at most kCellsTries times, then dropped.
  float min_distance = 0.0f;
  float aspect = 1.0f;  // > 0; stretches cells along x by this factor
  CellsMode mode = CellsMode::f1;
  bool invert = false;  // value 1 - v: bright points and dark borders for F1
  glm::vec4 color_a{0.0f, 0.0f, 0.0f, 1.0f};
  glm::vec4 color_b{1.0f};
};

// Draws per requested point before a point too close to others is given up.
inline constexpr int kCellsTries = 30;

// The feature points in texture coordinates [0, 1)^2, in the order drawn;
// fewer than p.points when min_distance rejected some.
std::vector<glm::dvec2> cells_points(const CellsParams& p);

// A width x height texture of lerp(color_a, color_b, value) at pixel centres.
// Distances wrap around the borders (x measured in units of aspect), so the
// texture tiles; a grid over the points keeps the cost per pixel independent
// of the number of points.
Texture cells_texture(const CellsParams& p);

}  // namespace kiln
