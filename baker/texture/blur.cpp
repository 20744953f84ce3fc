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
  std::vector<double> padded;  // data extended by the edge rule on both sides
  std::vector<double> sum;
};

void pad_line(Line& line, int pad, BlurEdges edges) {
  const size_t lanes = size_t(line.lanes);
  line.padded.resize((size_t(line.len) + 2 * size_t(pad)) * lanes);
  for (int i = -pad; i < line.len + pad; ++i) {
    const double* src = &line.data[size_t(edge_index(i, line.len, edges)) * lanes];
    std::copy(src, src + lanes, &line.padded[size_t(i + pad) * lanes]);
  }
}

// One box filter over every lane, as a running sum: O(1) per sample.
void box_pass(Line& line, const Box& box, BlurEdges edges) {
  const int pad = box.n + 1;
  const size_t lanes = size_t(line.lanes);
  pad_line(line, pad, edges);
  auto at = [&](int i) { return &line.padded[size_t(i + pad) * lanes]; };
  line.sum.assign(lanes, 0.0);
  for (int i = -box.n; i <= box.n; ++i)
    for (size_t k = 0; k < lanes; ++k) line.sum[k] += at(i)[k];
  for (int x = 0; x < line.len; ++x) {
    const double* outer_lo = at(x - box.n - 1);
    const double* outer_hi = at(x + box.n + 1);
    const double* leaving = at(x - box.n);
    double* out = &line.data[size_t(x) * lanes];
    for (size_t k = 0; k < lanes; ++k) {
      out[k] = (line.sum[k] + box.frac * (outer_lo[k] + outer_hi[k])) * box.inv_weight;
      line.sum[k] += outer_hi[k] - leaving[k];
    }
  }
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
