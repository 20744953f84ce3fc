#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include <gtest/gtest.h>

#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "baker/texture/bricks.h"
#include "baker/texture/cells.h"
#include "baker/texture/dots.h"
#include "baker/texture/glow.h"
#include "baker/texture/gradient.h"
#include "support/op_harness.h"
#include "support/texture_fixtures.h"
#include "support/threads.h"

namespace {

using kiln::test::seam_and_neighbour_difference;
using kiln::test::seam_and_neighbour_equal;

using kiln::Texture;

double red(const Texture& t, int x, int y) {
  return t.pixel(x, y)[0];
}

// For continuous patterns: the steepest slope may sit on the seam (a sine
// there differs by pi/2 of the mean), a texture that does not tile jumps more.
void expect_tiles(const Texture& t, const std::string& what) {
  for (bool vertical : {false, true}) {
    auto [seam, inner] = seam_and_neighbour_difference(t, vertical);
    EXPECT_GT(inner, 0.0) << what;
    EXPECT_LT(seam, 2.0 * inner) << what << " vertical " << vertical;
  }
}

void expect_flat_pieces_tile(const Texture& t, const std::string& what) {
  for (bool vertical : {false, true}) {
    auto [seam, inner] = seam_and_neighbour_equal(t, vertical);
    EXPECT_GT(seam, inner - 0.1) << what << " vertical " << vertical;
  }
}

// Runs `make` with one thread and with two and expects identical bytes.
template <class F>
void expect_thread_independent(F make) {
  Texture one, two;
  kiln::test::on_threads(1, [&] { one = make(); });
  kiln::test::on_threads(kiln::test::kManyThreads, [&] { two = make(); });
  EXPECT_EQ(one.rgba, two.rgba);
}

void expect_spec_complete(const char* name) {
  const kiln::OpSpec* spec = kiln::Registry::global().find(name);
  ASSERT_NE(spec, nullptr) << name;
  EXPECT_EQ(spec->version, 1);
  EXPECT_TRUE(spec->inputs.empty());
  EXPECT_FALSE(spec->doc.empty());
  for (const kiln::ParamSpec& p : spec->params) {
    EXPECT_FALSE(p.default_value.is_null()) << name << " " << p.name;
    EXPECT_FALSE(p.doc.empty()) << name << " " << p.name;
    bool bounded = (p.min && p.max) || !p.values.empty() || p.type == kiln::ParamType::Bool;
    EXPECT_TRUE(bounded) << name << " " << p.name;
  }
}

std::shared_ptr<Texture> run(const char* name, const nlohmann::json& overrides) {
  kiln::test::TestInputs inputs;
  return std::get<std::shared_ptr<Texture>>(kiln::test::run_op(name, overrides, inputs));
}

// ---- gradient

kiln::GradientParams gradient_params(kiln::GradientMode mode) {
  kiln::GradientParams p;
  p.width = 64;
  p.height = 48;
  p.mode = mode;
  return p;
}

TEST(Gradient, LinearAtAngleZeroRunsAlongX) {
  const Texture t = kiln::gradient_texture(gradient_params(kiln::GradientMode::linear));
  for (int y = 0; y < t.height; ++y)
    for (int x = 0; x < t.width; ++x) {
      EXPECT_EQ(red(t, x, y), red(t, x, 0)) << x << " " << y;
      if (x > 0) {
        EXPECT_GT(red(t, x, y), red(t, x - 1, y)) << x;
      }
    }
  EXPECT_LT(red(t, 0, 0), 1000);
  EXPECT_GT(red(t, t.width - 1, 0), 64535);
  // Alpha follows the colours too: both are opaque.
  EXPECT_EQ(t.pixel(3, 3)[3], 65535);
}

TEST(Gradient, LinearAtNinetyRunsDownY) {
  kiln::GradientParams p = gradient_params(kiln::GradientMode::linear);
  p.angle = 90.0f;
  const Texture t = kiln::gradient_texture(p);
  for (int y = 1; y < t.height; ++y)
    for (int x = 0; x < t.width; ++x) {
      EXPECT_NEAR(red(t, x, y), red(t, 0, y), 1.0);
      EXPECT_GT(red(t, x, y), red(t, x, y - 1));
    }
}

TEST(Gradient, RadialIsZeroAtTheCentreAndSymmetric) {
  kiln::GradientParams p = gradient_params(kiln::GradientMode::radial);
  p.height = 64;
  const Texture t = kiln::gradient_texture(p);
  EXPECT_LT(red(t, 32, 32), 2000);
  EXPECT_EQ(red(t, 0, 0), 65535);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) {
      EXPECT_NEAR(red(t, x, y), red(t, 63 - x, y), 1.0);
      EXPECT_NEAR(red(t, x, y), red(t, y, x), 1.0);
    }
}

TEST(Gradient, GaussianPeaksOnTheCentreLine) {
  const Texture t = kiln::gradient_texture(gradient_params(kiln::GradientMode::gaussian));
  // Angle 0: the bell varies along x, peaking at x = 0.5 on every row.
  for (int x = 1; x < 32; ++x) {
    EXPECT_GT(red(t, x, 5), red(t, x - 1, 5));
    EXPECT_NEAR(red(t, x, 5), red(t, 63 - x, 5), 1.0);
  }
  EXPECT_GT(red(t, 31, 0), 64000);
  EXPECT_LT(red(t, 0, 0), 2000);
}

TEST(Gradient, SineTilesForAnyAngle) {
  for (float angle : {30.0f, 45.0f, 117.0f, 200.0f}) {
    kiln::GradientParams p = gradient_params(kiln::GradientMode::sine);
    p.angle = angle;
    p.repeat = 3;
    const Texture t = kiln::gradient_texture(p);
    expect_tiles(t, "angle " + std::to_string(angle));
  }
  // Angle 0, repeat 4 over 64 pixels: a period of 16 pixels.
  const Texture t = kiln::gradient_texture(gradient_params(kiln::GradientMode::sine));
  for (int x = 0; x + 16 < 64; ++x) EXPECT_NEAR(red(t, x, 0), red(t, x + 16, 0), 1.0) << x;
}

TEST(Gradient, IndependentOfThreadCount) {
  expect_thread_independent([] {
    kiln::GradientParams p = gradient_params(kiln::GradientMode::gaussian);
    p.width = 131;
    p.height = 97;
    p.angle = 33.0f;
    return kiln::gradient_texture(p);
  });
}

TEST(GradientOp, SpecAndRegistryRun) {
  expect_spec_complete("texture.gradient");
  auto t = run("texture.gradient", {{"width", 20}, {"height", 10}, {"mode", "radial"}});
  EXPECT_EQ(t->width, 20);
  EXPECT_EQ(t->height, 10);
  kiln::GradientParams p = gradient_params(kiln::GradientMode::radial);
  p.width = 20;
  p.height = 10;
  EXPECT_EQ(t->rgba, kiln::gradient_texture(p).rgba);
}

// ---- cells

kiln::CellsParams cells_params() {
  kiln::CellsParams p;
  p.width = 128;
  p.height = 128;
  p.points = 16;
  p.seed = 7;
  return p;
}

TEST(Cells, F1IsZeroAtTheFeaturePoints) {
  const kiln::CellsParams p = cells_params();
  const Texture t = kiln::cells_texture(p);
  const std::vector<glm::dvec2> points = kiln::cells_points(p);
  ASSERT_EQ(points.size(), 16u);
  // The pixel holding a point is at most half a pixel diagonal away from it,
  // in units of the mean spacing 1 / sqrt(16).
  const double bound = 65535.0 * (std::sqrt(0.5) / 128.0) / 0.25 + 1.0;
  double mean = 0.0;
  for (size_t i = 0; i < t.rgba.size(); i += 4) mean += t.rgba[i];
  mean /= double(t.rgba.size() / 4);
  for (const glm::dvec2& q : points) {
    const int x = int(q.x * 128), y = int(q.y * 128);
    EXPECT_LE(red(t, x, y), bound) << x << " " << y;
  }
  EXPECT_GT(mean, 8.0 * bound);
}

TEST(Cells, TilesInEveryMode) {
  for (kiln::CellsMode mode :
       {kiln::CellsMode::f1, kiln::CellsMode::f2, kiln::CellsMode::f2_f1, kiln::CellsMode::cell}) {
    kiln::CellsParams p = cells_params();
    p.mode = mode;
    p.aspect = 1.7f;
    p.points = 40;
    const Texture t = kiln::cells_texture(p);
    const std::string what = "mode " + std::to_string(int(mode));
    if (mode == kiln::CellsMode::cell) {
      expect_flat_pieces_tile(t, what);
    } else {
      expect_tiles(t, what);
    }
  }
}

TEST(Cells, DeterministicPerSeedAndDifferentAcrossSeeds) {
  kiln::CellsParams p = cells_params();
  const Texture a = kiln::cells_texture(p);
  EXPECT_EQ(a.rgba, kiln::cells_texture(p).rgba);
  p.seed = 8;
  const Texture b = kiln::cells_texture(p);
  size_t differing = 0;
  for (size_t i = 0; i < a.rgba.size(); i += 4) differing += a.rgba[i] != b.rgba[i];
  EXPECT_GT(differing, a.rgba.size() / 4 / 2);
}

TEST(Cells, MinimumDistanceHoldsOnTheTorus) {
  kiln::CellsParams p = cells_params();
  p.points = 200;
  p.min_distance = 0.06f;
  p.aspect = 2.0f;
  const std::vector<glm::dvec2> points = kiln::cells_points(p);
  EXPECT_GT(points.size(), 20u);
  EXPECT_LE(points.size(), 200u);
  for (size_t i = 0; i < points.size(); ++i)
    for (size_t j = i + 1; j < points.size(); ++j) {
      double dx = points[i].x - points[j].x, dy = points[i].y - points[j].y;
      dx = (dx - std::round(dx)) / 2.0;
      dy -= std::round(dy);
      EXPECT_GE(std::sqrt(dx * dx + dy * dy), 0.06) << i << " " << j;
    }
}

// Brute force over every point and its 9 nearest periodic images.
std::pair<double, double> brute_f1_f2(const std::vector<glm::dvec2>& pts, double u, double v,
                                      double aspect) {
  double f1 = 1e9, f2 = 1e9;
  for (const glm::dvec2& q : pts)
    for (int sy = -1; sy <= 1; ++sy)
      for (int sx = -1; sx <= 1; ++sx) {
        const double dx = (q.x + sx - u) / aspect, dy = q.y + sy - v;
        const double d = std::sqrt(dx * dx + dy * dy);
        if (d < f1) {
          f2 = f1;
          f1 = d;
        } else if (d < f2) {
          f2 = d;
        }
      }
  return {f1, f2};
}

TEST(Cells, GridSearchMatchesBruteForce) {
  for (kiln::CellsMode mode : {kiln::CellsMode::f1, kiln::CellsMode::f2_f1}) {
    kiln::CellsParams p = cells_params();
    p.width = 64;
    p.height = 48;
    p.points = 23;
    p.aspect = 0.6f;
    p.mode = mode;
    const Texture t = kiln::cells_texture(p);
    const std::vector<glm::dvec2> pts = kiln::cells_points(p);
    const double spacing = std::sqrt(1.0 / (0.6 * double(pts.size())));
    for (int y = 0; y < p.height; ++y)
      for (int x = 0; x < p.width; ++x) {
        auto [f1, f2] = brute_f1_f2(pts, (x + 0.5) / p.width, (y + 0.5) / p.height, 0.6);
        const double v = mode == kiln::CellsMode::f1 ? f1 / spacing : (f2 - f1) / spacing;
        EXPECT_NEAR(red(t, x, y), kiln::to_unorm16(float(v)), 1.0) << x << " " << y;
      }
  }
}

TEST(Cells, OnePointStillHasASecondNeighbour) {
  kiln::CellsParams p = cells_params();
  p.points = 1;
  p.mode = kiln::CellsMode::f2;
  const Texture t = kiln::cells_texture(p);
  expect_tiles(t, "one point");
}

TEST(Cells, CellModeIsFlatPerCellAndInvertFlips) {
  kiln::CellsParams p = cells_params();
  p.mode = kiln::CellsMode::cell;
  const Texture a = kiln::cells_texture(p);
  p.invert = true;
  const Texture b = kiln::cells_texture(p);
  for (size_t i = 0; i < a.rgba.size(); i += 4) EXPECT_NEAR(a.rgba[i] + b.rgba[i], 65535, 1);
  // Few distinct values: one per cell.
  std::vector<uint16_t> values;
  for (size_t i = 0; i < a.rgba.size(); i += 4) values.push_back(a.rgba[i]);
  std::sort(values.begin(), values.end());
  values.erase(std::unique(values.begin(), values.end()), values.end());
  EXPECT_LE(values.size(), 16u);
  EXPECT_GT(values.size(), 8u);
}

TEST(Cells, IndependentOfThreadCount) {
  expect_thread_independent([] {
    kiln::CellsParams p = cells_params();
    p.width = 131;
    p.height = 97;
    p.points = 300;
    p.min_distance = 0.02f;
    p.mode = kiln::CellsMode::f2_f1;
    return kiln::cells_texture(p);
  });
}

TEST(CellsOp, SpecAndRegistryRun) {
  expect_spec_complete("texture.cells");
  auto t = run("texture.cells", {{"width", 32}, {"height", 16}, {"mode", "f2"}, {"seed", 3}});
  kiln::CellsParams p;
  p.width = 32;
  p.height = 16;
  p.mode = kiln::CellsMode::f2;
  p.seed = 3;
  EXPECT_EQ(t->rgba, kiln::cells_texture(p).rgba);
}

// ---- dots

TEST(Dots, TileAcrossTheSeam) {
  kiln::DotsParams p;
  p.width = 96;
  p.height = 64;
  p.count = 30;
  p.radius_min = 0.1f;
  p.radius_max = 0.2f;
  p.softness = 1.0f;
  expect_tiles(kiln::dots_texture(p), "soft dots");
  p.softness = 0.0f;
  p.radius_min = 0.05f;
  p.radius_max = 0.1f;
  expect_flat_pieces_tile(kiln::dots_texture(p), "hard dots");
  // Large dots on a small texture, each spanning many grid cells.
  p.width = 40;
  p.height = 30;
  p.radius_max = 0.25f;
  p.count = 4;
  p.softness = 1.0f;
  expect_tiles(kiln::dots_texture(p), "huge dots");
}

TEST(Dots, CoverageIsFullAtACentreAndZeroFarAway) {
  kiln::DotsParams p;
  p.width = 64;
  p.height = 64;
  p.count = 1;
  p.radius_min = p.radius_max = 0.1f;
  p.softness = 0.5f;
  const Texture t = kiln::dots_texture(p);
  uint16_t hi = 0;
  size_t background = 0;
  for (size_t i = 0; i < t.rgba.size(); i += 4) {
    hi = std::max(hi, t.rgba[i]);
    background += t.rgba[i] == 0;
  }
  EXPECT_EQ(hi, 65535);
  // One dot of radius 6.4 px covers at most pi r^2 ~ 129 pixels.
  EXPECT_GE(background, size_t(64 * 64 - 140));
}

TEST(Dots, IndependentOfThreadCount) {
  expect_thread_independent([] {
    kiln::DotsParams p;
    p.width = 131;
    p.height = 97;
    p.count = 500;
    return kiln::dots_texture(p);
  });
}

TEST(DotsOp, SpecRegistryRunAndBadRadii) {
  expect_spec_complete("texture.dots");
  auto t = run("texture.dots", {{"width", 40}, {"height", 30}, {"count", 10}});
  kiln::DotsParams p;
  p.width = 40;
  p.height = 30;
  p.count = 10;
  EXPECT_EQ(t->rgba, kiln::dots_texture(p).rgba);
  try {
    run("texture.dots", {{"radius", {0.2, 0.1}}});
    FAIL() << "expected OpError";
  } catch (const kiln::OpError& e) {
    EXPECT_EQ(e.param(), "radius");
  }
}

// ---- bricks

kiln::BricksParams bricks_params() {
  kiln::BricksParams p;
  p.width = 64;
  p.height = 64;
  p.count_x = 4;
  p.count_y = 8;
  p.joint = 0.25f;  // 2 pixels of mortar on 8-pixel rows
  p.variation = 0.0f;
  return p;
}

bool is_joint(const Texture& t, int x, int y, const kiln::BricksParams& p) {
  for (int k = 0; k < 4; ++k)
    if (t.pixel(x, y)[k] != kiln::to_unorm16(p.joint_color[k])) return false;
  return true;
}

TEST(Bricks, JointsLieOnTheRowLines) {
  const kiln::BricksParams p = bricks_params();
  const Texture t = kiln::bricks_texture(p);
  for (int y = 0; y < 64; ++y) {
    const int in_row = y % 8;
    const bool on_line = in_row == 0 || in_row == 7;
    for (int x = 0; x < 64; ++x) {
      if (on_line) {
        EXPECT_TRUE(is_joint(t, x, y, p)) << x << " " << y;
      }
    }
    // Horizontally, within a row, joints occur only near brick ends.
    if (!on_line) {
      const int shift = (y / 8) % 2 ? 8 : 0;  // half of a 16-pixel brick
      for (int x = 0; x < 64; ++x) {
        const int in_brick = ((x - shift) % 16 + 16) % 16;
        EXPECT_EQ(is_joint(t, x, y, p), in_brick == 0 || in_brick == 15) << x << " " << y;
      }
    }
  }
}

TEST(Bricks, TileAndVaryPerBrick) {
  kiln::BricksParams p = bricks_params();
  p.variation = 0.3f;
  p.offset = 0.3f;
  p.width = 80;
  const Texture t = kiln::bricks_texture(p);
  expect_tiles(t, "bricks");
  // Last row continues into the first: pixel rows 63 and 0 are both mortar.
  for (int x = 0; x < 80; ++x) EXPECT_TRUE(is_joint(t, x, 0, p) && is_joint(t, x, 63, p));
  // Bricks are flat inside but differ from one another.
  EXPECT_EQ(red(t, 3, 3), red(t, 10, 4));
  EXPECT_NE(red(t, 3, 3), red(t, 23, 3));
}

TEST(Bricks, IndependentOfThreadCount) {
  expect_thread_independent([] {
    kiln::BricksParams p = bricks_params();
    p.width = 131;
    p.height = 97;
    p.variation = 0.5f;
    return kiln::bricks_texture(p);
  });
}

TEST(BricksOp, SpecRegistryRunAndOddRows) {
  expect_spec_complete("texture.bricks");
  auto t = run("texture.bricks", {{"width", 32}, {"height", 32}, {"seed", 5}});
  kiln::BricksParams p;
  p.width = 32;
  p.height = 32;
  p.seed = 5;
  EXPECT_EQ(t->rgba, kiln::bricks_texture(p).rgba);
  EXPECT_NO_THROW(run("texture.bricks", {{"count_y", 5}, {"offset", 0.0}}));
  try {
    run("texture.bricks", {{"count_y", 5}});
    FAIL() << "expected OpError";
  } catch (const kiln::OpError& e) {
    EXPECT_EQ(e.param(), "count_y");
  }
}

// ---- glow

TEST(Glow, PeaksAtTheCentreAndIsSymmetric) {
  for (kiln::GlowShape shape : {kiln::GlowShape::ellipse, kiln::GlowShape::rect}) {
    kiln::GlowParams p;
    p.width = 64;
    p.height = 40;
    p.radii = {0.4f, 0.3f};
    p.power = 2.0f;
    p.shape = shape;
    const Texture t = kiln::glow_texture(p);
    double peak = 0.0;
    for (int y = 0; y < 40; ++y)
      for (int x = 0; x < 64; ++x) {
        peak = std::max(peak, red(t, x, y));
        EXPECT_EQ(red(t, x, y), red(t, 63 - x, y));
        EXPECT_EQ(red(t, x, y), red(t, x, 39 - y));
      }
    // The four pixels around the centre hold the peak; corners are background.
    EXPECT_EQ(red(t, 31, 19), peak);
    EXPECT_EQ(red(t, 32, 20), peak);
    EXPECT_GT(peak, 55000.0);
    EXPECT_EQ(red(t, 0, 0), 0.0);
    for (int x = 33; x < 64; ++x) EXPECT_LE(red(t, x, 20), red(t, x - 1, 20));
  }
}

TEST(Glow, OffCentreAndRectReach) {
  kiln::GlowParams p;
  p.width = 100;
  p.height = 100;
  p.center = {0.25f, 0.75f};
  p.radii = {0.1f, 0.1f};
  p.shape = kiln::GlowShape::rect;
  const Texture t = kiln::glow_texture(p);
  EXPECT_GT(red(t, 24, 74), 60000.0);
  // Rect distance: the same along the square's diagonal as along its axis.
  EXPECT_EQ(red(t, 25 + 5, 75 + 5), red(t, 25 + 5, 75));
  EXPECT_EQ(red(t, 36, 75), 0.0);
}

TEST(Glow, IndependentOfThreadCount) {
  expect_thread_independent([] {
    kiln::GlowParams p;
    p.width = 131;
    p.height = 97;
    p.power = 0.7f;
    return kiln::glow_texture(p);
  });
}

TEST(GlowOp, SpecAndRegistryRun) {
  expect_spec_complete("texture.glow");
  auto t = run("texture.glow",
               {{"width", 16}, {"height", 16}, {"center", {0.3, 0.6}}, {"shape", "rect"}});
  kiln::GlowParams p;
  p.width = 16;
  p.height = 16;
  p.center = {0.3f, 0.6f};
  p.shape = kiln::GlowShape::rect;
  EXPECT_EQ(t->rgba, kiln::glow_texture(p).rgba);
}

}  // namespace
