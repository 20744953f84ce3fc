#include "baker/texture/dots.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include "baker/texture/random.h"

namespace kiln {
namespace {

constexpr int kRowGrain = 16;

// One periodic image of a dot, in pixels, as stored in a grid cell.
struct Dot {
  double x, y, r;
};

}  // namespace

Texture dots_texture(const DotsParams& p) {
  Texture tex(p.width, p.height);
  const double side = std::min(p.width, p.height);
  SplitMix rng{uint64_t(p.seed) * 0x2545f4914f6cdd1dULL + 0x1234567ULL};
  std::vector<Dot> dots(size_t(p.count));
  for (Dot& d : dots) {
    d.x = rng.uniform() * p.width;
    d.y = rng.uniform() * p.height;
    d.r = (p.radius_min + (p.radius_max - p.radius_min) * rng.uniform()) * side;
  }
  // Cells an eighth of the largest dot wide or more: each dot lands in at most
  // 9 x 9 cells, and a pixel visits only the dots that may cover it.
  const double max_r = double(p.radius_max) * side;
  const double cell = std::max(4.0, max_r / 4.0);
  const int gx = std::max(1, int(p.width / cell)), gy = std::max(1, int(p.height / cell));
  const double cw = double(p.width) / gx, ch = double(p.height) / gy;
  std::vector<std::vector<Dot>> grid(size_t(gx) * gy);
  for (const Dot& d : dots) {
    // Unwrapped cell ranges: a cell index outside [0, g) is a periodic image.
    const int x0 = int(std::floor((d.x - d.r) / cw)), x1 = int(std::floor((d.x + d.r) / cw));
    const int y0 = int(std::floor((d.y - d.r) / ch)), y1 = int(std::floor((d.y + d.r) / ch));
    for (int cy = y0; cy <= y1; ++cy) {
      const int wy = ((cy % gy) + gy) % gy;
      const double oy = double((wy - cy) / gy) * p.height;
      for (int cx = x0; cx <= x1; ++cx) {
        const int wx = ((cx % gx) + gx) % gx;
        const double ox = double((wx - cx) / gx) * p.width;
        grid[size_t(wy) * gx + wx].push_back({d.x + ox, d.y + oy, d.r});
      }
    }
  }
  const glm::dvec4 a(p.background), b(p.color);
  auto rows = [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y < r.end(); ++y) {
      const double py = double(y) + 0.5;
      const int cy = std::min(int(py / ch), gy - 1);
      for (int x = 0; x < p.width; ++x) {
        const double px = double(x) + 0.5;
        const int cx = std::min(int(px / cw), gx - 1);
        double coverage = 0.0;
        for (const Dot& d : grid[size_t(cy) * gx + cx]) {
          const double dist = std::hypot(px - d.x, py - d.y);
          if (dist >= d.r) continue;
          // At least half a pixel of fade, so hard dots are not aliased.
          const double fade = std::max(double(p.softness) * d.r, 0.5);
          coverage = std::max(coverage, std::min(1.0, (d.r - dist) / fade));
        }
        const double t = coverage * coverage * (3.0 - 2.0 * coverage);
        const glm::dvec4 c = a + (b - a) * t;
        uint16_t* out = tex.pixel(x, y);
        for (int k = 0; k < 4; ++k) out[k] = to_unorm16(float(c[k]));
      }
    }
  };
  tbb::parallel_for(tbb::blocked_range<int>(0, p.height, kRowGrain), rows,
                    tbb::static_partitioner());
  return tex;
}

}  // namespace kiln
