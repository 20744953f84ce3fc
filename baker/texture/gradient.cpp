#include "baker/texture/gradient.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

namespace kiln {
namespace {

constexpr int kRowGrain = 16;

}  // namespace

double gradient_value(const GradientParams& p, double u, double v) {
  const double a = double(p.angle) * std::numbers::pi / 180.0;
  const double cx = std::cos(a), cy = std::sin(a);
  const double du = u - 0.5, dv = v - 0.5;
  switch (p.mode) {
    case GradientMode::linear: {
      // Half the projected extent of the unit square: the corners reach 0 and 1.
      const double e = 0.5 * (std::abs(cx) + std::abs(cy));
      return std::clamp((du * cx + dv * cy + e) / (2.0 * e), 0.0, 1.0);
    }
    case GradientMode::radial:
      return std::clamp(2.0 * std::sqrt(du * du + dv * dv), 0.0, 1.0);
    case GradientMode::gaussian: {
      const double s = (du * cx + dv * cy) / double(p.sigma);
      return std::exp(-0.5 * s * s);
    }
    case GradientMode::sine: {
      const double kx = std::round(p.repeat * cx), ky = std::round(p.repeat * cy);
      return 0.5 + 0.5 * std::sin(2.0 * std::numbers::pi * (kx * u + ky * v));
    }
  }
  return 0.0;
}

Texture gradient_texture(const GradientParams& p) {
  Texture tex(p.width, p.height);
  const glm::dvec4 a(p.color_a), b(p.color_b);
  auto rows = [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y < r.end(); ++y) {
      const double v = (double(y) + 0.5) / double(p.height);
      for (int x = 0; x < p.width; ++x) {
        const double t = gradient_value(p, (double(x) + 0.5) / double(p.width), v);
        const glm::dvec4 c = a + (b - a) * t;
        uint16_t* px = tex.pixel(x, y);
        for (int k = 0; k < 4; ++k) px[k] = to_unorm16(float(c[k]));
      }
    }
  };
  tbb::parallel_for(tbb::blocked_range<int>(0, p.height, kRowGrain), rows,
                    tbb::static_partitioner());
  return tex;
}

}  // namespace kiln
