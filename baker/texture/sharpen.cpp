#include "baker/texture/sharpen.h"

#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

namespace kiln {

void sharpen_texture(Texture& tex, const SharpenParams& p) {
  if (tex.width <= 0 || tex.height <= 0 || p.amount == 0.0f || p.radius <= 0.0f) return;
  Texture blurred = tex;
  blur_texture(blurred, BlurParams{p.radius, p.radius, 3, p.edges});
  const double amount = p.amount;
  auto rows = [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y < r.end(); ++y) {
      uint16_t* row = tex.pixel(0, y);
      const uint16_t* soft = blurred.pixel(0, y);
      for (int x = 0; x < tex.width; ++x)
        for (int k = 0; k < 3; ++k) {
          const size_t i = size_t(x) * 4 + size_t(k);
          const double v = row[i] + amount * (double(row[i]) - double(soft[i]));
          row[i] = uint16_t(std::clamp(v, 0.0, 65535.0) + 0.5);
        }
    }
  };
  tbb::parallel_for(tbb::blocked_range<int>(0, tex.height, 16), rows, tbb::static_partitioner());
}

}  // namespace kiln
