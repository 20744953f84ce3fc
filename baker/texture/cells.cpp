#include "baker/texture/cells.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include "baker/graph/cancel.h"
#include "baker/texture/random.h"

namespace kiln {
namespace {

constexpr int kRowGrain = 16;
constexpr int kMaxGridSide = 512;

// Wellons' "lowbias32", for the per-cell random values.
uint32_t mix32(uint32_t x) {
  x ^= x >> 16;
  x *= 0x7feb352dU;
  x ^= x >> 15;
  x *= 0x846ca68bU;
  x ^= x >> 16;
  return x;
}

int wrap(int i, int n) {
  return ((i % n) + n) % n;
}

// Points bucketed by a gx x gy grid over the unit square. Cells are about one
// mean point spacing wide in the stretched metric, so a search visits few.
struct Grid {
  int gx = 1, gy = 1;
  double inv_aspect = 1.0;
  std::vector<std::vector<int>> cells;
  std::vector<glm::dvec2> points;

  Grid(int requested, double aspect) : inv_aspect(1.0 / aspect) {
    const double n = std::max(1, requested);
    gx = std::clamp(int(std::lround(std::sqrt(n / aspect))), 1, kMaxGridSide);
    gy = std::clamp(int(std::lround(std::sqrt(n * aspect))), 1, kMaxGridSide);
    cells.resize(size_t(gx) * gy);
  }

  int cell_x(double u) const { return std::min(int(u * gx), gx - 1); }
  int cell_y(double v) const { return std::min(int(v * gy), gy - 1); }
  // The smaller side of a cell in the metric: a lower bound on the distance
  // gained by each further ring of cells.
  double cell_step() const { return std::min(inv_aspect / gx, 1.0 / gy); }

  void add(glm::dvec2 p) {
    cells[size_t(cell_y(p.y)) * gx + cell_x(p.x)].push_back(int(points.size()));
    points.push_back(p);
  }

  // Visits every point image in the cell at unwrapped offset (ox, oy) from
  // cell (cx, cy), with its squared metric distance to (u, v).
  template <class F>
  void visit(int cx, int cy, int ox, int oy, double u, double v, F&& f) const {
    const int ux = cx + ox, uy = cy + oy;
    const int wx = wrap(ux, gx), wy = wrap(uy, gy);
    // A cell index outside the grid is a periodic image one texture over.
    const double sx = double((ux - wx) / gx), sy = double((uy - wy) / gy);
    for (int id : cells[size_t(wy) * gx + wx]) {
      const double dx = (points[id].x + sx - u) * inv_aspect, dy = points[id].y + sy - v;
      f(id, dx * dx + dy * dy);
    }
  }

  // Visits the cells whose Chebyshev offset from (cx, cy) is exactly r.
  template <class F>
  void ring(int cx, int cy, int r, double u, double v, F&& f) const {
    if (r == 0) return visit(cx, cy, 0, 0, u, v, f);
    for (int o = -r; o <= r; ++o) {
      visit(cx, cy, o, -r, u, v, f);
      visit(cx, cy, o, r, u, v, f);
    }
    for (int o = -r + 1; o <= r - 1; ++o) {
      visit(cx, cy, -r, o, u, v, f);
      visit(cx, cy, r, o, u, v, f);
    }
  }

  bool too_close(glm::dvec2 c, double min_dist) const {
    const double md2 = min_dist * min_dist;
    const int reach = int(std::ceil(min_dist / cell_step())) + 1;
    if (double(2 * reach + 1) * (2 * reach + 1) > double(points.size())) {
      // Scanning the window would cost more than checking every point.
      for (const glm::dvec2& p : points) {
        double dx = p.x - c.x, dy = p.y - c.y;
        dx = (dx - std::round(dx)) * inv_aspect;
        dy -= std::round(dy);
        if (dx * dx + dy * dy < md2) return true;
      }
      return false;
    }
    bool close = false;
    const int cx = cell_x(c.x), cy = cell_y(c.y);
    for (int r = 0; r <= reach && !close; ++r)
      ring(cx, cy, r, c.x, c.y, [&](int, double d2) { close = close || d2 < md2; });
    return close;
  }
};

Grid make_grid(const CellsParams& p) {
  Grid grid(p.points, p.aspect);
  SplitMix rng{uint64_t(p.seed) * 0xd1342543de82ef95ULL + 0x5851f42d4c957f2dULL};
  for (int i = 0; i < p.points; ++i) {
    for (int t = 0; t < kCellsTries; ++t) {
      const double u = rng.uniform();
      const glm::dvec2 c(u, rng.uniform());
      if (p.min_distance <= 0.0f || !grid.too_close(c, p.min_distance)) {
        grid.add(c);
        break;
      }
    }
  }
  return grid;
}

}  // namespace

std::vector<glm::dvec2> cells_points(const CellsParams& p) {
  return make_grid(p).points;
}

Texture cells_texture(const CellsParams& p) {
  Texture tex(p.width, p.height);
  const Grid grid = make_grid(p);
  // Mean spacing of the points in the metric (area 1 / aspect).
  const double spacing = std::sqrt(1.0 / (double(p.aspect) * double(grid.points.size())));
  const double step = grid.cell_step();
  const uint32_t salt = mix32(p.seed ^ 0x68e31da4U);
  const glm::dvec4 a(p.color_a), b(p.color_b);
  // A large texture of many cells takes long: a cancelled bake stops within a row.
  const CancelCheck check_cancel;
  auto rows = [&](const tbb::blocked_range<int>& r) {
    for (int y = r.begin(); y < r.end(); ++y) {
      check_cancel();
      const double v = (double(y) + 0.5) / double(p.height);
      const int cy = grid.cell_y(v);
      for (int x = 0; x < p.width; ++x) {
        const double u = (double(x) + 0.5) / double(p.width);
        const int cx = grid.cell_x(u);
        double f1 = std::numeric_limits<double>::infinity(), f2 = f1;
        int nearest = 0;
        auto keep = [&](int id, double d2) {
          if (d2 < f1) {
            f2 = f1;
            f1 = d2;
            nearest = id;
          } else if (d2 < f2) {
            f2 = d2;
          }
        };
        // Ring r + 1 is at least r steps away: stop once F2 is nearer.
        for (int ring = 0;; ++ring) {
          grid.ring(cx, cy, ring, u, v, keep);
          const double bound = double(ring) * step;
          if (f2 <= bound * bound) break;
        }
        const double d1 = std::sqrt(f1), d2 = std::sqrt(f2);
        double t = 0.0;
        switch (p.mode) {
          case CellsMode::f1:
            t = d1 / spacing;
            break;
          case CellsMode::f2:
            t = d2 / (1.5 * spacing);
            break;
          case CellsMode::f2_f1:
            t = (d2 - d1) / spacing;
            break;
          case CellsMode::cell:
            t = double(mix32(uint32_t(nearest) ^ salt) >> 8) * (1.0 / double(1 << 24));
            break;
        }
        t = std::clamp(t, 0.0, 1.0);
        if (p.invert) t = 1.0 - t;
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
