#include "baker/texture/combine.h"

#include <algorithm>
#include <cmath>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

namespace kiln {
namespace {

constexpr int kRowGrain = 16;

// Calls f(row index) for every row, in parallel.
template <class F>
void for_each_row(int height, F f) {
  tbb::parallel_for(
      tbb::blocked_range<int>(0, height, kRowGrain),
      [&](const tbb::blocked_range<int>& r) {
        for (int y = r.begin(); y < r.end(); ++y) f(y);
      },
      tbb::static_partitioner());
}

float blend(MergeMode mode, float a, float b) {
  switch (mode) {
    case MergeMode::add:
      return a + b;
    case MergeMode::sub:
      return a - b;
    case MergeMode::mul:
      return a * b;
    case MergeMode::difference:
      return std::fabs(a - b);
    case MergeMode::brightness:
      return b < 0.5f ? a * (2.0f * b) : 1.0f - (1.0f - a) * (2.0f - 2.0f * b);
    case MergeMode::hardlight:
      return b < 0.5f ? 2.0f * a * b : 1.0f - 2.0f * (1.0f - a) * (1.0f - b);
    case MergeMode::screen:
    case MergeMode::addsmooth:
      return 1.0f - (1.0f - a) * (1.0f - b);
    case MergeMode::min:
      return std::min(a, b);
    case MergeMode::max:
      return std::max(a, b);
    case MergeMode::alpha:
      break;  // not per channel: see over()
  }
  return a;
}

void over(uint16_t* base, const uint16_t* top) {
  const float ta = from_unorm16(top[3]), ba = from_unorm16(base[3]);
  const float keep = ba * (1.0f - ta);
  const float oa = ta + keep;
  // Nothing over nothing: keep the base's colour rather than inventing black.
  if (!(oa > 0.0f)) return;
  for (int k = 0; k < 3; ++k)
    base[k] = to_unorm16((from_unorm16(top[k]) * ta + from_unorm16(base[k]) * keep) / oa);
  base[3] = to_unorm16(oa);
}

}  // namespace

void merge_into(Texture& base, const Texture& top, MergeMode mode) {
  for_each_row(base.height, [&](int y) {
    uint16_t* a = base.pixel(0, y);
    const uint16_t* b = top.pixel(0, y);
    if (mode == MergeMode::alpha) {
      for (int x = 0; x < base.width; ++x) over(a + 4 * x, b + 4 * x);
      return;
    }
    // min and max select a value, so they stay exact without the float trip.
    if (mode == MergeMode::min || mode == MergeMode::max) {
      for (int i = 0; i < base.width * 4; ++i)
        a[i] = mode == MergeMode::min ? std::min(a[i], b[i]) : std::max(a[i], b[i]);
      return;
    }
    for (int i = 0; i < base.width * 4; ++i)
      a[i] = to_unorm16(blend(mode, from_unorm16(a[i]), from_unorm16(b[i])));
  });
}

void mask_into(Texture& a, const Texture& b, const Texture& mask, MaskMode mode) {
  for_each_row(a.height, [&](int y) {
    uint16_t* pa = a.pixel(0, y);
    const uint16_t* pb = b.pixel(0, y);
    const uint16_t* pm = mask.pixel(0, y);
    for (int x = 0; x < a.width; ++x, pa += 4, pb += 4, pm += 4) {
      const float m = from_unorm16(pm[0]);
      for (int k = 0; k < 4; ++k) {
        const float va = from_unorm16(pa[k]), vb = from_unorm16(pb[k]);
        float v = va;
        switch (mode) {
          case MaskMode::mix:
            v = va * (1.0f - m) + vb * m;
            break;
          case MaskMode::add:
            v = va + vb * m;
            break;
          case MaskMode::sub:
            v = va - vb * m;
            break;
          case MaskMode::mul:
            v = va * (1.0f - m + vb * m);
            break;
        }
        pa[k] = to_unorm16(v);
      }
    }
  });
}

}  // namespace kiln
