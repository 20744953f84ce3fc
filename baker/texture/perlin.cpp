#include "baker/texture/perlin.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include "baker/graph/cancel.h"

namespace kiln {
namespace {

// A strong 32-bit integer mix (Wellons' "lowbias32"): neighbouring lattice
// points and seeds must give unrelated gradients.
uint32_t mix32(uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

// Improved Perlin's quintic fade: C2-continuous across cell borders.
double fade(double t) {
  return t * t * t * (t * (t * 6.0 - 15.0) + 10.0);
}

// Dot product of one of eight gradients (axes and diagonals) with (x, y). With
// these gradients the interpolated noise stays within [-1, 1]. A table, not a
// switch: the hash is random, so branches would mispredict on every corner.
double grad(uint32_t h, double x, double y) {
  static constexpr double gx[8] = {1, -1, 1, -1, 1, -1, 0, 0};
  static constexpr double gy[8] = {1, 1, -1, -1, 0, 0, 1, -1};
  return gx[h & 7] * x + gy[h & 7] * y;
}

int64_t wrap(int64_t i, int64_t period) {
  if (i >= 0 && i < period) return i;
  const int64_t r = i % period;
  return r < 0 ? r + period : r;
}

double lerp(double a, double b, double t) {
  return a + (b - a) * t;
}

// One lattice row of one octave: the part of a noise lookup that depends only
// on y, hashed once per row instead of once per pixel. The gradient at (ix, iy)
// is picked by mix32(ix ^ mix32(iy ^ mix32(seed))).
struct NoiseRow {
  int64_t period = 1;
  uint32_t mixed_seed = 0;
  double dy = 0.0, fade_y = 0.0;
  uint32_t row0 = 0, row1 = 0;  // partial hashes of the cell's two lattice rows

  NoiseRow(int64_t p, uint32_t seed) : period(p), mixed_seed(mix32(seed)) {}

  void set_y(double y) {
    const double fy = std::floor(y);
    dy = y - fy;
    fade_y = fade(dy);
    const int64_t y0 = wrap(int64_t(fy), period), y1 = y0 + 1 == period ? 0 : y0 + 1;
    row0 = mix32(uint32_t(y0) ^ mixed_seed);
    row1 = mix32(uint32_t(y1) ^ mixed_seed);
  }

  double at(double x) const {
    const double fx = std::floor(x);
    const double dx = x - fx;
    const int64_t x0 = wrap(int64_t(fx), period), x1 = x0 + 1 == period ? 0 : x0 + 1;
    const double n00 = grad(mix32(uint32_t(x0) ^ row0), dx, dy);
    const double n10 = grad(mix32(uint32_t(x1) ^ row0), dx - 1.0, dy);
    const double n01 = grad(mix32(uint32_t(x0) ^ row1), dx, dy - 1.0);
    const double n11 = grad(mix32(uint32_t(x1) ^ row1), dx - 1.0, dy - 1.0);
    const double u = fade(dx);
    return lerp(lerp(n00, n10, u), lerp(n01, n11, u), fade_y);
  }
};

// The octave stack of perlin_fbm, set to one v at a time, so that the texture
// and perlin_fbm compute exactly the same values.
class FbmRow {
 public:
  FbmRow(int frequency, int octaves, double persistence, uint32_t seed) {
    double amplitude = 1.0, power = 0.0;
    int64_t period = frequency;
    for (int o = 0; o < octaves; ++o) {
      // Each octave gets its own lattice so octaves do not correlate at the origin.
      octaves_.push_back(
          {NoiseRow(period, mix32(seed ^ mix32(uint32_t(o) + 0x9e3779b9U))), amplitude});
      power += amplitude * amplitude;
      amplitude *= persistence;
      period *= 2;
    }
    // Octaves are nearly uncorrelated, so dividing by the RMS amplitude keeps
    // the contrast of one octave however many are added (a plain sum of
    // amplitudes would wash it out).
    inv_norm_ = 1.0 / std::sqrt(power);
  }

  void set_v(double v) {
    for (Octave& o : octaves_) o.row.set_y(v * double(o.row.period));
  }

  double at(double u) const {
    double sum = 0.0;
    for (const Octave& o : octaves_) sum += o.amplitude * o.row.at(u * double(o.row.period));
    return sum * inv_norm_;
  }

 private:
  struct Octave {
    NoiseRow row;
    double amplitude;
  };
  std::vector<Octave> octaves_;
  double inv_norm_ = 1.0;
};

// Rows per task: enough work to amortise scheduling on small textures.
constexpr int kRowGrain = 8;

}  // namespace

double perlin_noise(double x, double y, int period, uint32_t seed) {
  NoiseRow row(period, seed);
  row.set_y(y);
  return row.at(x);
}

double perlin_fbm(double u, double v, int frequency, int octaves, double persistence,
                  uint32_t seed) {
  FbmRow row(frequency, octaves, persistence, seed);
  row.set_v(v);
  return row.at(u);
}

double perlin_shape(double n, PerlinMode mode, double amplify, double gamma) {
  const double a = amplify * n;
  double v = 0.0;
  switch (mode) {
    case PerlinMode::norm:
      v = 0.5 + 0.5 * a;
      break;
    case PerlinMode::abs:
      v = std::abs(a);
      break;
    case PerlinMode::sin:
      v = 0.5 + 0.5 * std::sin(std::numbers::pi * a);
      break;
    case PerlinMode::abs_sin:
      v = std::abs(std::sin(std::numbers::pi * a));
      break;
  }
  v = std::clamp(v, 0.0, 1.0);
  return gamma == 1.0 ? v : std::pow(v, gamma);
}

Texture perlin_texture(const PerlinParams& p) {
  Texture tex(p.width, p.height);
  const glm::dvec4 a(p.color_a), b(p.color_b);
  const FbmRow prototype(p.frequency, p.octaves, p.persistence, p.seed);
  // Many octaves of a large texture take long: a cancelled bake stops within a row.
  const CancelCheck check_cancel;
  auto rows = [&](const tbb::blocked_range<int>& r) {
    FbmRow fbm = prototype;
    for (int y = r.begin(); y < r.end(); ++y) {
      check_cancel();
      fbm.set_v((double(y) + 0.5) / double(p.height));
      for (int x = 0; x < p.width; ++x) {
        const double n = fbm.at((double(x) + 0.5) / double(p.width));
        const double t = perlin_shape(n, p.mode, p.amplify, p.gamma);
        const glm::dvec4 c = a + (b - a) * t;
        uint16_t* px = tex.pixel(x, y);
        for (int k = 0; k < 4; ++k) px[k] = to_unorm16(float(c[k]));
      }
    }
  };
  tbb::parallel_for(tbb::blocked_range<int>(0, p.height, kRowGrain), rows,
                    tbb::static_partitioner());
  return tex;
}

}  // namespace kiln
