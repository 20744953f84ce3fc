#include "baker/texture/glow.h"

#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

namespace kiln {
namespace {

constexpr int kRowGrain = 16;

}  // namespace

Texture glow_texture(const GlowParams& p) {
  Texture tex(p.width, p.height);
  const glm::dvec4 a(p.background), b(p.color);
  // Offsets in pixels from a centre in pixels: for a centred glow, mirrored
  // pixels get exactly negated offsets, so the result is exactly symmetric.
  const double cx = double(p.center.x) * p.width, cy = double(p.center.y) * p.height;
  const double rx = double(p.radii.x) * p.width, ry = double(p.radii.y) * p.height;
  auto rows = [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y < r.end(); ++y) {
      const double dy = std::abs((double(y) + 0.5 - cy) / ry);
      for (int x = 0; x < p.width; ++x) {
        const double dx = std::abs((double(x) + 0.5 - cx) / rx);
        const double d =
            p.shape == GlowShape::ellipse ? std::sqrt(dx * dx + dy * dy) : std::max(dx, dy);
        const double f = std::max(0.0, 1.0 - d);
        const double t = p.power == 1.0f ? f : std::pow(f, double(p.power));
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
