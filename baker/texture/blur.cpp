#include "baker/texture/blur.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

namespace kiln {
namespace {

// A normalised box of 2n + 1 taps of weight 1 plus one tap of weight `frac`
// on each side, so that radius n + frac has total weight 2 * radius + 1.
struct Box {
  int n = 0;
  double frac = 0.0;
  double inv_weight = 1.0;
};

Box make_box(float radius) {
  Box b;
  b.n = int(std::floor(radius));
  b.frac = double(radius) - double(b.n);
  b.inv_weight = 1.0 / (2.0 * b.n + 1.0 + 2.0 * b.frac);
  return b;
}

int edge_index(int i, int len, BlurEdges edges) {
  if (edges == BlurEdges::clamp) return std::clamp(i, 0, len - 1);
  const int r = i % len;
  return r < 0 ? r + len : r;
}

// `lanes` independent signals of length `len`, interleaved (sample i of lane k
// at data[i * lanes + k]), so that a row's RGBA or a block of columns is
// filtered in one sweep. Doubles keep the passes free of intermediate rounding.
struct Line {
  int len = 0;
  int lanes = 0;
  std::vector<double> data;
  std::vector<double> out;  // the pass's result, swapped with data afterwards
  std::vector<double> sum;
};

// One box filter over every lane, as a running sum: O(1) per sample. The edge
// rule is applied only where the window leaves the line, so the interior
// reads the samples directly.
void box_pass(Line& line, const Box& box, BlurEdges edges) {
  const size_t lanes = size_t(line.lanes);
  const int len = line.len;
  const double* in = line.data.data();
  line.out.resize(line.data.size());
  double* out = line.out.data();
  auto at = [&](int i) {
    if (i < 0 || i >= len) i = edge_index(i, len, edges);
    return in + size_t(i) * lanes;
  };
  line.sum.assign(lanes, 0.0);
  double* sum = line.sum.data();
  for (int i = -box.n; i <= box.n; ++i) {
    const double* v = at(i);
    for (size_t k = 0; k < lanes; ++k) sum[k] += v[k];
  }
  const double frac = box.frac, inv = box.inv_weight;
  auto step = [&](int x, const double* outer_lo, const double* outer_hi, const double* leaving) {
    double* o = out + size_t(x) * lanes;
    for (size_t k = 0; k < lanes; ++k) {
      o[k] = (sum[k] + frac * (outer_lo[k] + outer_hi[k])) * inv;
      sum[k] += outer_hi[k] - leaving[k];
    }
  };
  // Interior: every tap of the window, and the next one, inside the line.
  const int lo = std::min(len, box.n + 1);
  const int hi = std::max(lo, len - box.n - 1);
  for (int x = 0; x < lo; ++x) step(x, at(x - box.n - 1), at(x + box.n + 1), at(x - box.n));
  for (int x = lo; x < hi; ++x) {
    const double* base = in + size_t(x) * lanes;
    const size_t reach = size_t(box.n + 1) * lanes;
    step(x, base - reach, base + reach, base - reach + lanes);
  }
  for (int x = hi; x < len; ++x) step(x, at(x - box.n - 1), at(x + box.n + 1), at(x - box.n));
  line.data.swap(line.out);
}

uint16_t round_unorm16(double v) {
  return uint16_t(std::clamp(v, 0.0, 65535.0) + 0.5);
}

// Rows per task, and pixel columns filtered together: 16 RGBA16 pixels are two
// cache lines, so the vertical pass reads whole lines.
constexpr int kRowGrain = 8;
constexpr int kColumnBlock = 16;

void blur_rows(Texture& tex, const Box& box, int passes, BlurEdges edges) {
  auto rows = [&](const tbb::blocked_range<int>& r) {
    Line line;
    line.len = tex.width;
    line.lanes = 4;
    line.data.resize(size_t(tex.width) * 4);
    for (int y = r.begin(); y < r.end(); ++y) {
      uint16_t* row = tex.pixel(0, y);
      std::copy(row, row + line.data.size(), line.data.begin());
      for (int p = 0; p < passes; ++p) box_pass(line, box, edges);
      std::transform(line.data.begin(), line.data.end(), row, round_unorm16);
    }
  };
  tbb::parallel_for(tbb::blocked_range<int>(0, tex.height, kRowGrain), rows,
                    tbb::static_partitioner());
}

void blur_columns(Texture& tex, const Box& box, int passes, BlurEdges edges) {
  const int blocks = (tex.width + kColumnBlock - 1) / kColumnBlock;
  auto columns = [&](const tbb::blocked_range<int>& r) {
    Line line;
    line.len = tex.height;
    for (int b = r.begin(); b < r.end(); ++b) {
      const int x0 = b * kColumnBlock;
      const int x1 = std::min(tex.width, x0 + kColumnBlock);
      line.lanes = (x1 - x0) * 4;
      const size_t lanes = size_t(line.lanes);
      line.data.resize(size_t(tex.height) * lanes);
      for (int y = 0; y < tex.height; ++y)
        std::copy(tex.pixel(x0, y), tex.pixel(x0, y) + lanes, &line.data[size_t(y) * lanes]);
      for (int p = 0; p < passes; ++p) box_pass(line, box, edges);
      for (int y = 0; y < tex.height; ++y) {
        const double* src = &line.data[size_t(y) * lanes];
        std::transform(src, src + lanes, tex.pixel(x0, y), round_unorm16);
      }
    }
  };
  tbb::parallel_for(tbb::blocked_range<int>(0, blocks, 1), columns, tbb::static_partitioner());
}

}  // namespace

void blur_texture(Texture& tex, const BlurParams& p) {
  if (tex.width <= 0 || tex.height <= 0) return;
  if (p.radius_x > 0.0f) blur_rows(tex, make_box(p.radius_x), p.passes, p.edges);
  if (p.radius_y > 0.0f) blur_columns(tex, make_box(p.radius_y), p.passes, p.edges);
}

}  // namespace kiln
