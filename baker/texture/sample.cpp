#include "baker/texture/sample.h"

#include <algorithm>
#include <cmath>
#include <string>

namespace kiln {

bool parse_sample_filter(const std::string& name, SampleFilter& out) {
  if (name == "nearest") {
    out = SampleFilter::nearest;
    return true;
  }
  if (name == "bilinear") {
    out = SampleFilter::bilinear;
    return true;
  }
  return false;
}

namespace {

// Far-away positions are folded (wrap) or pinned (clamp) in double before the
// conversion to int, which would overflow otherwise.
int floor_index(double v, int len, Edges edges) {
  const double f = std::floor(v);
  if (edges == Edges::wrap) {
    const double r = f - std::floor(f / len) * len;
    return std::clamp(int(r), 0, len - 1);
  }
  return int(std::clamp(f, -1.0, double(len)));
}

glm::vec4 load(const Texture& tex, int x, int y) {
  const uint16_t* p = tex.pixel(x, y);
  return {from_unorm16(p[0]), from_unorm16(p[1]), from_unorm16(p[2]), from_unorm16(p[3])};
}

}  // namespace

glm::vec4 sample_texture(const Texture& tex, double x, double y, SampleFilter filter, Edges edges) {
  if (!std::isfinite(x) || !std::isfinite(y)) return load(tex, 0, 0);
  const int w = tex.width, h = tex.height;
  if (filter == SampleFilter::nearest) {
    const int ix = edge_index(floor_index(x, w, edges), w, edges);
    const int iy = edge_index(floor_index(y, h, edges), h, edges);
    return load(tex, ix, iy);
  }
  const double sx = x - 0.5, sy = y - 0.5;
  const int x0 = floor_index(sx, w, edges), y0 = floor_index(sy, h, edges);
  const float fx = float(sx - std::floor(sx)), fy = float(sy - std::floor(sy));
  const int xa = edge_index(x0, w, edges), xb = edge_index(x0 + 1, w, edges);
  const int ya = edge_index(y0, h, edges), yb = edge_index(y0 + 1, h, edges);
  // Zero weights skip their taps so that a position on a pixel centre returns
  // the stored value bit for bit.
  glm::vec4 top = load(tex, xa, ya), bottom = load(tex, xa, yb);
  if (fx > 0.0f) {
    top += (load(tex, xb, ya) - top) * fx;
    bottom += (load(tex, xb, yb) - bottom) * fx;
  }
  if (fy > 0.0f) top += (bottom - top) * fy;
  return top;
}

}  // namespace kiln
