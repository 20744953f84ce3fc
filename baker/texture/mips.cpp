#include "baker/texture/mips.h"

#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

namespace kiln {
namespace {

// sRGB-encoded 16-bit value to linear light, tabulated once (exact EOTF).
const std::vector<double>& srgb_to_linear_table() {
  static const std::vector<double> table = [] {
    std::vector<double> t(65536);
    for (size_t i = 0; i < t.size(); ++i) {
      double c = double(i) / 65535.0;
      t[i] = c <= 0.04045 ? c / 12.92 : std::pow((c + 0.055) / 1.055, 2.4);
    }
    return t;
  }();
  return table;
}

double linear_to_srgb(double l) {
  return l <= 0.0031308 ? l * 12.92 : 1.055 * std::pow(l, 1.0 / 2.4) - 0.055;
}

uint16_t round_unorm16(double v) {
  if (!(v > 0.0)) return 0;
  if (v >= 1.0) return 65535;
  return uint16_t(v * 65535.0 + 0.5);
}

// Averages the source texels [x0, x1) x [y0, y1) into `out`.
void box_texel(const Texture& src, int x0, int x1, int y0, int y1, bool srgb, uint16_t* out) {
  const std::vector<double>& lin = srgb_to_linear_table();
  double sum[4] = {0.0, 0.0, 0.0, 0.0};
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      const uint16_t* p = src.pixel(x, y);
      for (int c = 0; c < 3; ++c) sum[c] += srgb ? lin[p[c]] : double(p[c]) / 65535.0;
      sum[3] += double(p[3]) / 65535.0;
    }
  const double n = double((x1 - x0) * (y1 - y0));
  for (int c = 0; c < 4; ++c) {
    double mean = sum[c] / n;
    out[c] = round_unorm16(srgb && c < 3 ? linear_to_srgb(mean) : mean);
  }
}

}  // namespace

Texture mip_down(const Texture& src, bool srgb) {
  const int w = std::max(1, src.width / 2);
  const int h = std::max(1, src.height / 2);
  Texture dst(w, h);
  dst.storage = src.storage;
  tbb::parallel_for(
      tbb::blocked_range<int>(0, h, 16),
      [&](const tbb::blocked_range<int>& rows) {
        for (int y = rows.begin(); y < rows.end(); ++y) {
          const int y0 = std::min(2 * y, src.height - 1);
          const int y1 = std::min(2 * y + 2, src.height);
          for (int x = 0; x < w; ++x) {
            const int x0 = std::min(2 * x, src.width - 1);
            const int x1 = std::min(2 * x + 2, src.width);
            box_texel(src, x0, x1, y0, y1, srgb, dst.pixel(x, y));
          }
        }
      },
      tbb::static_partitioner());
  return dst;
}

std::vector<Texture> mip_chain(const Texture& base, bool srgb) {
  std::vector<Texture> chain{base};
  while (chain.back().width > 1 || chain.back().height > 1)
    chain.push_back(mip_down(chain.back(), srgb));
  return chain;
}

}  // namespace kiln
