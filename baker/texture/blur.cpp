#include "baker/texture/blur.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

namespace kiln {
namespace {

// Samples between passes are fixed point with kFracBits fractional bits, so
// the running window sums are exact integers: they never drift, whatever the
// line length, and int32 lanes vectorise twice as wide as doubles. 5 bits is
// the most that keeps the widest window (radius 256: 513 taps, plus the two
// partial ones kept apart) of 16-bit values below 2^31.
constexpr int kFracBits = 5;
constexpr int kMaxRadius = 256;
static_assert(int64_t(2 * kMaxRadius + 2) * (int64_t(65535) << kFracBits) < (int64_t(1) << 31));

// A normalised box of 2n + 1 taps of weight 1 plus one tap of weight `frac`
// on each side, so that radius n + frac has total weight 2 * radius + 1.
struct Box {
  int n = 0;
  float frac = 0.0f;
  float inv_weight = 1.0f;
};

Box make_box(float radius) {
  Box b;
  b.n = int(std::floor(radius));
  b.frac = radius - float(b.n);
  b.inv_weight = float(1.0 / (2.0 * b.n + 1.0 + 2.0 * double(b.frac)));
  return b;
}

// L interleaved signals of length `len` (sample i of lane k at i * L + k): a
// row's RGBA, or the RGBA of a block of columns. Each of the two buffers has
// room for `pad` samples beyond either end, where the edge rule is written out
// before a pass, so the pass itself never tests for the borders.
template <int L>
struct Line {
  int len = 0;
  int pad = 0;
  std::vector<int32_t> a, b;

  Line(int length, int radius) : len(length), pad(radius + 1) {
    a.resize(size_t(len + 2 * pad) * L);
    b.resize(a.size());
  }
  int32_t* start(std::vector<int32_t>& v) { return v.data() + size_t(pad) * L; }

  // Fills the padding of `v` from its samples [0, len) by the edge rule.
  void fill_edges(std::vector<int32_t>& v, Edges edges) {
    int32_t* s = start(v);
    for (int i = 1; i <= pad; ++i) {
      std::copy_n(s + size_t(edge_index(-i, len, edges)) * L, L, s - ptrdiff_t(i) * L);
      std::copy_n(s + size_t(edge_index(len - 1 + i, len, edges)) * L, L,
                  s + ptrdiff_t(len - 1 + i) * L);
    }
  }
};

// Four int32 or float lanes in one SSE register. GCC's vector extensions
// (also in Clang) state the vectorisation outright: the window sums stay in
// registers across the whole line, which the auto-vectoriser does not manage
// for a loop-carried array, and the result is the same on every x86-64.
typedef int32_t i32x4 __attribute__((vector_size(16)));
typedef float f32x4 __attribute__((vector_size(16)));

inline i32x4 load4(const int32_t* p) {
  i32x4 v;
  std::memcpy(&v, p, sizeof v);
  return v;
}

inline void store4(int32_t* p, i32x4 v) {
  std::memcpy(p, &v, sizeof v);
}

// One box filter as a running sum: O(1) per sample whatever the radius. `in`
// is readable from sample -(n + 1) to len + n; `out` gets samples [0, len).
template <int L, bool kFrac>
void box_pass(const int32_t* __restrict in, int32_t* __restrict out, int len, const Box& box) {
  static_assert(L % 4 == 0);
  constexpr int V = L / 4;
  i32x4 sum[V] = {};
  for (int i = -box.n; i <= box.n; ++i)
    for (int j = 0; j < V; ++j) sum[j] += load4(in + ptrdiff_t(i) * L + 4 * j);
  const f32x4 frac = {box.frac, box.frac, box.frac, box.frac};
  const f32x4 inv = {box.inv_weight, box.inv_weight, box.inv_weight, box.inv_weight};
  const f32x4 half = {0.5f, 0.5f, 0.5f, 0.5f};
  const ptrdiff_t reach = ptrdiff_t(box.n + 1) * L;
  for (int x = 0; x < len; ++x) {
    const int32_t* c = in + ptrdiff_t(x) * L;
    const int32_t* lo = c - reach;  // the partial tap below; lo + L leaves the window
    const int32_t* hi = c + reach;  // the partial tap above; it enters the window
    int32_t* o = out + ptrdiff_t(x) * L;
#pragma GCC unroll 8
    for (int j = 0; j < V; ++j) {
      const i32x4 h = load4(hi + 4 * j);
      f32x4 v = __builtin_convertvector(sum[j], f32x4);
      if constexpr (kFrac) v += frac * __builtin_convertvector(load4(lo + 4 * j) + h, f32x4);
      // Values are >= 0, so truncating v + 0.5 rounds to nearest.
      store4(o + 4 * j, __builtin_convertvector(v * inv + half, i32x4));
      sum[j] += h - load4(lo + L + 4 * j);
    }
  }
}

// Runs every pass over line.a (already filled), leaving the result in line.a.
template <int L>
void blur_line(Line<L>& line, const Box& box, int passes, Edges edges) {
  for (int p = 0; p < passes; ++p) {
    line.fill_edges(line.a, edges);
    if (box.frac > 0.0f)
      box_pass<L, true>(line.start(line.a), line.start(line.b), line.len, box);
    else
      box_pass<L, false>(line.start(line.a), line.start(line.b), line.len, box);
    line.a.swap(line.b);
  }
}

inline int32_t to_fixed(uint16_t v) {
  return int32_t(v) << kFracBits;
}

inline uint16_t from_fixed(int32_t v) {
  return uint16_t(std::min((v + (1 << (kFracBits - 1))) >> kFracBits, 65535));
}

// Rows per task, and pixel columns filtered together: 8 RGBA16 pixels are one
// cache line, and a block's two buffers of a 2048-high texture (2 x 266 KiB)
// stay in a core's L2 cache.
constexpr int kRowGrain = 8;
constexpr int kColumnBlock = 8;

void blur_rows(Texture& tex, const Box& box, int passes, Edges edges) {
  auto rows = [&](const tbb::blocked_range<int>& r) {
    Line<4> line(tex.width, box.n);
    const size_t count = size_t(tex.width) * 4;
    for (int y = r.begin(); y < r.end(); ++y) {
      uint16_t* row = tex.pixel(0, y);
      std::transform(row, row + count, line.start(line.a), to_fixed);
      blur_line(line, box, passes, edges);
      std::transform(line.start(line.a), line.start(line.a) + count, row, from_fixed);
    }
  };
  tbb::parallel_for(tbb::blocked_range<int>(0, tex.height, kRowGrain), rows,
                    tbb::static_partitioner());
}

void blur_columns(Texture& tex, const Box& box, int passes, Edges edges) {
  constexpr int L = kColumnBlock * 4;
  const int blocks = (tex.width + kColumnBlock - 1) / kColumnBlock;
  auto columns = [&](const tbb::blocked_range<int>& r) {
    Line<L> line(tex.height, box.n);
    for (int b = r.begin(); b < r.end(); ++b) {
      const int x0 = b * kColumnBlock;
      // The last block may be narrower; its unused lanes carry zeros.
      const size_t lanes = size_t(std::min(tex.width - x0, kColumnBlock)) * 4;
      int32_t* s = line.start(line.a);
      for (int y = 0; y < tex.height; ++y) {
        int32_t* dst = s + size_t(y) * L;
        std::transform(tex.pixel(x0, y), tex.pixel(x0, y) + lanes, dst, to_fixed);
        std::fill(dst + lanes, dst + L, 0);
      }
      blur_line(line, box, passes, edges);
      s = line.start(line.a);
      for (int y = 0; y < tex.height; ++y) {
        const int32_t* src = s + size_t(y) * L;
        std::transform(src, src + lanes, tex.pixel(x0, y), from_fixed);
      }
    }
  };
  tbb::parallel_for(tbb::blocked_range<int>(0, blocks, 1), columns, tbb::static_partitioner());
}

}  // namespace

void blur_texture(Texture& tex, const BlurParams& p) {
  if (tex.width <= 0 || tex.height <= 0) return;
  const float rx = std::min(p.radius_x, float(kMaxRadius));
  const float ry = std::min(p.radius_y, float(kMaxRadius));
  if (rx > 0.0f) blur_rows(tex, make_box(rx), p.passes, p.edges);
  if (ry > 0.0f) blur_columns(tex, make_box(ry), p.passes, p.edges);
}

}  // namespace kiln
