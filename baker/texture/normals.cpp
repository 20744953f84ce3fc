#include "baker/texture/normals.h"

#include <cmath>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

namespace kiln {
Texture height_to_normals(const Texture& height, const NormalParams& p) {
  const int w = height.width, h = height.height;
  Texture out(w, h);
  if (w <= 0 || h <= 0) return out;
  // Heights once per pixel, so every difference reads the same float.
  std::vector<float> hv(size_t(w) * size_t(h));
  for (size_t i = 0; i < hv.size(); ++i) {
    const uint16_t* px = &height.rgba[i * 4];
    hv[i] = p.source == HeightSource::red
                ? from_unorm16(px[0])
                : 0.2126f * from_unorm16(px[0]) + 0.7152f * from_unorm16(px[1]) +
                      0.0722f * from_unorm16(px[2]);
  }
  auto at = [&](int x, int y) {
    return hv[size_t(edge_index(y, h, p.edges)) * size_t(w) + size_t(edge_index(x, w, p.edges))];
  };
  auto rows = [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y < r.end(); ++y)
      for (int x = 0; x < w; ++x) {
        const float dx = 0.5f * (at(x + 1, y) - at(x - 1, y));
        // Image rows run downwards, +Y runs upwards: the slope towards the top
        // of the image is the negated row difference.
        const float dy_up = -0.5f * (at(x, y + 1) - at(x, y - 1));
        float nx = -p.strength * dx, ny = -p.strength * dy_up, nz = 1.0f;
        const float inv = 1.0f / std::sqrt(nx * nx + ny * ny + nz * nz);
        nx *= inv;
        ny *= inv;
        nz *= inv;
        uint16_t* o = out.pixel(x, y);
        o[0] = to_unorm16(nx * 0.5f + 0.5f);
        o[1] = to_unorm16(ny * 0.5f + 0.5f);
        o[2] = to_unorm16(nz * 0.5f + 0.5f);
        o[3] = 65535;
      }
  };
  tbb::parallel_for(tbb::blocked_range<int>(0, h, 16), rows, tbb::static_partitioner());
  return out;
}

}  // namespace kiln
