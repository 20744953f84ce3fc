#include "baker/texture/warp.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

namespace kiln {
namespace {

// Rows in fixed blocks: each pixel is written by exactly one task, so the bytes
// do not depend on the thread count.
template <class RowFn>
void for_rows(int height, const RowFn& row) {
  tbb::parallel_for(
      tbb::blocked_range<int>(0, height, 16),
      [&](const tbb::blocked_range<int>& r) {
        for (int y = r.begin(); y < r.end(); ++y) row(y);
      },
      tbb::static_partitioner());
}

double radians(double degrees) {
  return degrees * (std::numbers::pi / 180.0);
}

// cos and sin of an angle in degrees, exact for multiples of 90 so that quarter
// turns map pixel centres onto pixel centres without drift.
void cos_sin(double degrees, double& c, double& s) {
  const double turns = degrees / 90.0;
  if (turns == std::floor(turns)) {
    const int q = int(std::fmod(std::fmod(turns, 4.0) + 4.0, 4.0));
    const double cs[4] = {1.0, 0.0, -1.0, 0.0};
    c = cs[q];
    s = cs[(q + 3) % 4];
    return;
  }
  c = std::cos(radians(degrees));
  s = std::sin(radians(degrees));
}

}  // namespace

Texture transform_texture(const Texture& src, const TransformParams& p) {
  const int wo = p.width > 0 ? p.width : src.width;
  const int ho = p.height > 0 ? p.height : src.height;
  Texture out(wo, ho);
  if (src.width <= 0 || src.height <= 0) return out;
  const double ws = src.width, hs = src.height;
  const double rx = ws / wo, ry = hs / ho;  // source pixels per output pixel
  double c, s;
  cos_sin(p.rotate, c, s);
  const double cx = double(p.centre.x) * ws, cy = double(p.centre.y) * hs;
  const double ox = double(p.offset.x) * ws, oy = double(p.offset.y) * hs;
  const double isx = 1.0 / double(p.scale.x), isy = 1.0 / double(p.scale.y);
  for_rows(ho, [&](int y) {
    const double qy = (y + 0.5) * ry - cy - oy;
    for (int x = 0; x < wo; ++x) {
      const double qx = (x + 0.5) * rx - cx - ox;
      // The inverse of rotate-then-scale about the centre.
      const double ux = (c * qx + s * qy) * isx;
      const double uy = (-s * qx + c * qy) * isy;
      store_sample(out.pixel(x, y), sample_texture(src, cx + ux, cy + uy, p.filter, p.edges));
    }
  });
  return out;
}

Texture distort_texture(const Texture& src, const Texture& map, const DistortParams& p) {
  if (src.width <= 0 || src.height <= 0 || map.width <= 0 || map.height <= 0) return src;
  Texture out(src.width, src.height);
  const bool same_size = map.width == src.width && map.height == src.height;
  const double mx = double(map.width) / src.width, my = double(map.height) / src.height;
  const double k = double(p.amount) / 32768.0;
  for_rows(src.height, [&](int y) {
    for (int x = 0; x < src.width; ++x) {
      double r, g;
      if (same_size) {
        r = map.pixel(x, y)[0];
        g = map.pixel(x, y)[1];
      } else {
        const glm::vec4 m =
            sample_texture(map, (x + 0.5) * mx, (y + 0.5) * my, SampleFilter::bilinear, p.edges);
        r = double(m.r) * 65535.0;
        g = double(m.g) * 65535.0;
      }
      const double sx = x + 0.5 + (r - 32768.0) * k;
      const double sy = y + 0.5 + (g - 32768.0) * k;
      store_sample(out.pixel(x, y), sample_texture(src, sx, sy, p.filter, p.edges));
    }
  });
  return out;
}

namespace {

// Shared by twirl and bulge: pixels within `radius` (texture units of the
// smaller side) of the centre read the source at centre + map(d, r / radius),
// the others are copied.
template <class Map>
Texture radial_warp(const Texture& src, float radius, glm::vec2 centre, SampleFilter filter,
                    Edges edges, const Map& map) {
  Texture out = src;
  if (src.width <= 0 || src.height <= 0) return out;
  const double rad = double(radius) * std::min(src.width, src.height);
  if (!(rad > 0.0)) return out;
  const double cx = double(centre.x) * src.width, cy = double(centre.y) * src.height;
  for_rows(src.height, [&](int y) {
    const double dy = y + 0.5 - cy;
    for (int x = 0; x < src.width; ++x) {
      const double dx = x + 0.5 - cx;
      const double r = std::sqrt(dx * dx + dy * dy);
      if (r >= rad) continue;
      const glm::dvec2 d = map(glm::dvec2(dx, dy), r / rad);
      store_sample(out.pixel(x, y), sample_texture(src, cx + d.x, cy + d.y, filter, edges));
    }
  });
  return out;
}

}  // namespace

Texture twirl_texture(const Texture& src, const TwirlParams& p) {
  const double angle = radians(p.angle);
  return radial_warp(src, p.radius, p.centre, p.filter, p.edges, [&](glm::dvec2 d, double t) {
    const double a = angle * (1.0 - t) * (1.0 - t);
    const double c = std::cos(a), s = std::sin(a);
    return glm::dvec2(c * d.x + s * d.y, -s * d.x + c * d.y);
  });
}

Texture bulge_texture(const Texture& src, const BulgeParams& p) {
  const double amount = p.amount;
  return radial_warp(src, p.radius, p.centre, p.filter, p.edges, [&](glm::dvec2 d, double t) {
    return d * (1.0 - amount * (1.0 - t) * (1.0 - t));
  });
}

void paste_texture(Texture& bg, const Texture& image, const PasteParams& p) {
  if (bg.width <= 0 || bg.height <= 0 || image.width <= 0 || image.height <= 0) return;
  const double w = bg.width, h = bg.height;
  const double wi = image.width, hi = image.height;
  double c, s;
  cos_sin(p.rotate, c, s);
  const double px = double(p.position.x) * w, py = double(p.position.y) * h;
  const double isx = 1.0 / double(p.scale.x), isy = 1.0 / double(p.scale.y);
  for_rows(bg.height, [&](int y) {
    double qy = y + 0.5 - py;
    if (p.wrap) qy -= h * std::floor(qy / h + 0.5);
    for (int x = 0; x < bg.width; ++x) {
      double qx = x + 0.5 - px;
      if (p.wrap) qx -= w * std::floor(qx / w + 0.5);
      const double ix = (c * qx + s * qy) * isx + 0.5 * wi;
      const double iy = (-s * qx + c * qy) * isy + 0.5 * hi;
      if (!(ix >= 0.0 && ix < wi && iy >= 0.0 && iy < hi)) continue;
      const glm::vec4 v = sample_texture(image, ix, iy, p.filter, Edges::clamp);
      if (!(v.a > 0.0f)) continue;
      uint16_t* o = bg.pixel(x, y);
      const float a = std::min(v.a, 1.0f);
      for (int k = 0; k < 3; ++k) {
        const float b = from_unorm16(o[k]);
        o[k] = to_unorm16(b + (v[k] - b) * a);
      }
      o[3] = to_unorm16(a + from_unorm16(o[3]) * (1.0f - a));
    }
  });
}

}  // namespace kiln
