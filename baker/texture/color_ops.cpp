#include "baker/texture/color_ops.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

namespace kiln {
namespace {

constexpr int kRowGrain = 16;

// Calls f(px) for every pixel, rows in parallel.
template <class F>
void for_each_pixel(Texture& tex, F f) {
  auto rows = [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y < r.end(); ++y) {
      uint16_t* px = tex.pixel(0, y);
      for (int x = 0; x < tex.width; ++x, px += 4) f(px);
    }
  };
  tbb::parallel_for(tbb::blocked_range<int>(0, tex.height, kRowGrain), rows,
                    tbb::static_partitioner());
}

// A curve over every 16-bit value, applied to RGB: one evaluation per value
// instead of per pixel, and trivially the same for every thread count.
void apply_rgb_table(Texture& tex, const std::vector<uint16_t>& table) {
  for_each_pixel(tex, [&](uint16_t* px) {
    for (int k = 0; k < 3; ++k) px[k] = table[px[k]];
  });
}

template <class F>
std::vector<uint16_t> make_table(F curve) {
  std::vector<uint16_t> table(65536);
  for (int v = 0; v < 65536; ++v) table[size_t(v)] = to_unorm16(curve(from_unorm16(uint16_t(v))));
  return table;
}

uint16_t unorm16_d(double v) {
  if (!(v > 0.0)) return 0;
  if (v >= 1.0) return 65535;
  return uint16_t(v * 65535.0 + 0.5);
}

// Hue in [0, 6), saturation and value in [0, 1].
struct Hsv {
  double h, s, v;
};

Hsv rgb_to_hsv(double r, double g, double b) {
  const double mx = std::max({r, g, b}), mn = std::min({r, g, b});
  const double d = mx - mn;
  Hsv o{0.0, mx > 0.0 ? d / mx : 0.0, mx};
  if (d > 0.0) {
    if (mx == r)
      o.h = (g - b) / d;
    else if (mx == g)
      o.h = 2.0 + (b - r) / d;
    else
      o.h = 4.0 + (r - g) / d;
    if (o.h < 0.0) o.h += 6.0;
  }
  return o;
}

std::array<double, 3> hsv_to_rgb(const Hsv& c) {
  const double h = c.h - 6.0 * std::floor(c.h / 6.0);
  const int sector = std::min(int(h), 5);
  const double f = h - sector;
  const double p = c.v * (1.0 - c.s), q = c.v * (1.0 - c.s * f), t = c.v * (1.0 - c.s * (1.0 - f));
  switch (sector) {
    case 0:
      return {c.v, t, p};
    case 1:
      return {q, c.v, p};
    case 2:
      return {p, c.v, t};
    case 3:
      return {p, q, c.v};
    case 4:
      return {t, p, c.v};
    default:
      return {c.v, p, q};
  }
}

}  // namespace

void color_texture(Texture& tex, ColorMode mode, glm::vec4 color, float amount) {
  switch (mode) {
    case ColorMode::mul:
      for_each_pixel(tex, [&](uint16_t* px) {
        for (int k = 0; k < 4; ++k) px[k] = to_unorm16(from_unorm16(px[k]) * color[k]);
      });
      return;
    case ColorMode::add:
    case ColorMode::sub: {
      const float sign = mode == ColorMode::add ? 1.0f : -1.0f;
      for_each_pixel(tex, [&](uint16_t* px) {
        for (int k = 0; k < 3; ++k) px[k] = to_unorm16(from_unorm16(px[k]) + sign * color[k]);
      });
      return;
    }
    case ColorMode::gray:
      for_each_pixel(tex, [](uint16_t* px) {
        const uint16_t y = unorm16_d((0.2126 * px[0] + 0.7152 * px[1] + 0.0722 * px[2]) / 65535.0);
        px[0] = px[1] = px[2] = y;
      });
      return;
    case ColorMode::invert:
      for_each_pixel(tex, [](uint16_t* px) {
        for (int k = 0; k < 3; ++k) px[k] = uint16_t(65535 - px[k]);
      });
      return;
    case ColorMode::scale:
      apply_rgb_table(tex, make_table([amount](float v) { return v * amount; }));
      return;
  }
}

bool hscb_is_identity(const HscbParams& p) {
  return p.hue == 0.0f && p.saturation == 1.0f && p.contrast == 1.0f && p.brightness == 0.0f;
}

void hscb_texture(Texture& tex, const HscbParams& p) {
  // The HSV round trip is not exact in the last bit, so the identity must not
  // go through it.
  if (hscb_is_identity(p)) return;
  const double hue_shift = double(p.hue) / 60.0;
  const bool hsv_step = p.hue != 0.0f || p.saturation != 1.0f;
  for_each_pixel(tex, [&](uint16_t* px) {
    std::array<double, 3> c = {px[0] / 65535.0, px[1] / 65535.0, px[2] / 65535.0};
    if (hsv_step) {
      Hsv hsv = rgb_to_hsv(c[0], c[1], c[2]);
      hsv.h += hue_shift;
      hsv.s = std::min(1.0, hsv.s * double(p.saturation));
      c = hsv_to_rgb(hsv);
    }
    for (int k = 0; k < 3; ++k)
      px[k] = unorm16_d((c[size_t(k)] - 0.5) * double(p.contrast) + 0.5 + double(p.brightness));
  });
}

void levels_texture(Texture& tex, const LevelsParams& p) {
  if (p.in_black == 0.0f && p.in_white == 1.0f && p.gamma == 1.0f && p.out_black == 0.0f &&
      p.out_white == 1.0f)
    return;
  const double range = double(p.in_white) - double(p.in_black);
  const double inv_gamma = 1.0 / double(p.gamma);
  std::vector<uint16_t> table(65536);
  for (int v = 0; v < 65536; ++v) {
    const double t = std::clamp((v / 65535.0 - double(p.in_black)) / range, 0.0, 1.0);
    const double g = p.gamma == 1.0f ? t : std::pow(t, inv_gamma);
    // The lerp form hits both endpoints exactly, so in_black and in_white give
    // the same 16-bit values as the output points would on their own.
    table[size_t(v)] = to_unorm16(float(double(p.out_black) * (1.0 - g) + double(p.out_white) * g));
  }
  apply_rgb_table(tex, table);
}

}  // namespace kiln
