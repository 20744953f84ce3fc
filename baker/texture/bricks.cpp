#include "baker/texture/bricks.h"

#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

namespace kiln {
namespace {

constexpr int kRowGrain = 16;

// Wellons' "lowbias32": neighbouring bricks must get unrelated variations.
uint32_t mix32(uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

// Uniform in [-1, 1] per brick.
double brick_jitter(int column, int row, uint32_t seed) {
  const uint32_t h = mix32(uint32_t(column) ^ mix32(uint32_t(row) ^ mix32(seed ^ 0xb5297a4dU)));
  return double(h >> 8) * (2.0 / double(1 << 24)) - 1.0;
}

}  // namespace

Texture bricks_texture(const BricksParams& p) {
  Texture tex(p.width, p.height);
  const double bw = double(p.width) / p.count_x, bh = double(p.height) / p.count_y;
  const double half_joint = 0.5 * double(p.joint) * bh;
  const glm::dvec4 brick(p.brick_color);
  uint16_t joint_px[4];
  for (int k = 0; k < 4; ++k) joint_px[k] = to_unorm16(p.joint_color[k]);
  auto rows = [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y < r.end(); ++y) {
      const double fy = (double(y) + 0.5) / bh;
      const int row = std::min(int(fy), p.count_y - 1);
      const double dy = std::min(fy - row, row + 1 - fy) * bh;
      const double shift = (row & 1) ? double(p.offset) : 0.0;
      for (int x = 0; x < p.width; ++x) {
        uint16_t* px = tex.pixel(x, y);
        double fx = (double(x) + 0.5) / bw - shift;
        fx -= std::floor(fx / p.count_x) * p.count_x;  // wrap into [0, count_x)
        const int column = std::min(int(fx), p.count_x - 1);
        const double dx = std::min(fx - column, column + 1 - fx) * bw;
        if (std::min(dx, dy) < half_joint) {
          std::copy(joint_px, joint_px + 4, px);
          continue;
        }
        const double scale = 1.0 + double(p.variation) * brick_jitter(column, row, p.seed);
        for (int k = 0; k < 3; ++k) px[k] = to_unorm16(float(brick[k] * scale));
        px[3] = to_unorm16(float(brick[3]));
      }
    }
  };
  tbb::parallel_for(tbb::blocked_range<int>(0, p.height, kRowGrain), rows,
                    tbb::static_partitioner());
  return tex;
}

}  // namespace kiln
