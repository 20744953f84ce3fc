// Textures that tests build their cases from.
#pragma once

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <random>
#include <utility>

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

// A w x h texture with every pixel (r, g, b, a).
inline Texture flat_texture(int w, int h, uint16_t r, uint16_t g, uint16_t b, uint16_t a) {
  Texture t(w, h);
  for (size_t i = 0; i < t.rgba.size(); i += 4) {
    t.rgba[i] = r;
    t.rgba[i + 1] = g;
    t.rgba[i + 2] = b;
    t.rgba[i + 3] = a;
  }
  return t;
}

// The largest difference of any channel of any pixel; a and b have one size.
inline int max_abs_difference(const Texture& a, const Texture& b) {
  int d = 0;
  for (size_t i = 0; i < a.rgba.size(); ++i) d = std::max(d, std::abs(int(a.rgba[i]) - b.rgba[i]));
  return d;
}

namespace detail {
// Sums f(first, second) of red-channel neighbour pairs across the wrap-around
// seam and between ordinary neighbours, along x (or y when `vertical`), as
// means per pair.
template <class F>
std::pair<double, double> seam_and_inner_means(const Texture& t, bool vertical, F f) {
  const int len = vertical ? t.height : t.width;
  const int across = vertical ? t.width : t.height;
  auto at = [&](int along, int other) {
    return double(vertical ? t.pixel(other, along)[0] : t.pixel(along, other)[0]);
  };
  double seam = 0.0, inner = 0.0;
  for (int o = 0; o < across; ++o) {
    seam += f(at(len - 1, o), at(0, o));
    for (int i = 0; i + 1 < len; ++i) inner += f(at(i + 1, o), at(i, o));
  }
  return {seam / across, inner / (double(across) * (len - 1))};
}
}  // namespace detail

// Mean absolute red difference across the wrap-around seam, and between
// ordinary neighbours: a tiling texture's seam is no steeper than its inside.
inline std::pair<double, double> seam_and_neighbour_difference(const Texture& t, bool vertical) {
  return detail::seam_and_inner_means(t, vertical,
                                      [](double a, double b) { return std::abs(a - b); });
}

// Fractions of equal red neighbours across the seam and elsewhere: for
// piecewise-flat patterns, where differences count edges rather than slopes.
inline std::pair<double, double> seam_and_neighbour_equal(const Texture& t, bool vertical) {
  return detail::seam_and_inner_means(t, vertical,
                                      [](double a, double b) { return a == b ? 1.0 : 0.0; });
}

}  // namespace kiln::test
