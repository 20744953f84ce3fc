#include <algorithm>
#include <cmath>
#include <memory>
#include <variant>
#include <vector>

#include <gtest/gtest.h>

#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "baker/texture/perlin.h"
#include "support/op_harness.h"
#include "support/texture_fixtures.h"
#include "support/threads.h"

namespace {

using kiln::test::seam_and_neighbour_difference;

using kiln::PerlinMode;
using kiln::PerlinParams;
using kiln::Texture;

// Runs generator op `name` (generators take no inputs) with its defaults updated by `overrides`.
std::shared_ptr<Texture> run_texture_op(const char* name, const nlohmann::json& overrides) {
  kiln::test::TestInputs none;
  return std::get<std::shared_ptr<Texture>>(kiln::test::run_op(name, overrides, none, "test_op"));
}

// Red channel of pixel (x, y) in [0, 1].
double red(const Texture& t, int x, int y) {
  return kiln::from_unorm16(t.pixel(x, y)[0]);
}

TEST(TextureOps, EveryParamHasDefaultRangeAndDoc) {
  for (const char* name : {"texture.flat", "texture.perlin"}) {
    const kiln::OpSpec* spec = kiln::Registry::global().find(name);
    ASSERT_NE(spec, nullptr) << name;
    EXPECT_EQ(spec->version, 1);
    EXPECT_FALSE(spec->doc.empty());
    EXPECT_TRUE(spec->inputs.empty());
    for (const kiln::ParamSpec& p : spec->params) {
      EXPECT_FALSE(p.default_value.is_null()) << name << "." << p.name;
      EXPECT_FALSE(p.doc.empty()) << name << "." << p.name;
      const bool ranged = (p.min && p.max) || !p.values.empty();
      EXPECT_TRUE(ranged) << name << "." << p.name;
    }
  }
}

TEST(TextureFlat, FillsEveryPixelWithTheColour) {
  auto tex = run_texture_op("texture.flat",
                            {{"width", 7}, {"height", 5}, {"color", {0.25, 0.5, 0.75, 1}}});
  ASSERT_TRUE(tex);
  EXPECT_EQ(tex->width, 7);
  EXPECT_EQ(tex->height, 5);
  ASSERT_EQ(tex->rgba.size(), 7u * 5u * 4u);
  const uint16_t want[4] = {kiln::to_unorm16(0.25f), kiln::to_unorm16(0.5f),
                            kiln::to_unorm16(0.75f), 65535};
  for (int y = 0; y < 5; ++y)
    for (int x = 0; x < 7; ++x)
      for (int k = 0; k < 4; ++k) ASSERT_EQ(tex->pixel(x, y)[k], want[k]) << x << "," << y;
}

TEST(PerlinNoise, ZeroAtLatticePoints) {
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 8; ++x) EXPECT_EQ(kiln::perlin_noise(x, y, 8, 42), 0.0);
}

TEST(PerlinNoise, RepeatsWithItsPeriod) {
  for (double x = 0.05; x < 5.0; x += 0.37) {
    const double y = 0.61 * x + 0.2;
    const double n = kiln::perlin_noise(x, y, 5, 7);
    EXPECT_NEAR(kiln::perlin_noise(x + 5.0, y, 5, 7), n, 1e-12);
    EXPECT_NEAR(kiln::perlin_noise(x, y + 5.0, 5, 7), n, 1e-12);
    EXPECT_NEAR(kiln::perlin_noise(x - 10.0, y - 5.0, 5, 7), n, 1e-12);
  }
}

TEST(PerlinNoise, StaysInUnitRangeAndVaries) {
  double lo = 0.0, hi = 0.0;
  for (int i = 0; i < 200; ++i)
    for (int j = 0; j < 200; ++j) {
      const double n = kiln::perlin_noise(i * 0.037, j * 0.041, 64, 3);
      ASSERT_LE(std::abs(n), 1.0);
      lo = std::min(lo, n);
      hi = std::max(hi, n);
    }
  EXPECT_LT(lo, -0.5);
  EXPECT_GT(hi, 0.5);
}

TEST(PerlinShape, ModesAndGamma) {
  EXPECT_DOUBLE_EQ(kiln::perlin_shape(0.0, PerlinMode::norm, 1.0, 1.0), 0.5);
  EXPECT_DOUBLE_EQ(kiln::perlin_shape(-1.0, PerlinMode::norm, 1.0, 1.0), 0.0);
  EXPECT_DOUBLE_EQ(kiln::perlin_shape(1.0, PerlinMode::norm, 1.0, 1.0), 1.0);
  EXPECT_DOUBLE_EQ(kiln::perlin_shape(-0.3, PerlinMode::abs, 2.0, 1.0), 0.6);
  EXPECT_NEAR(kiln::perlin_shape(0.5, PerlinMode::sin, 1.0, 1.0), 1.0, 1e-12);
  EXPECT_NEAR(kiln::perlin_shape(-0.5, PerlinMode::abs_sin, 1.0, 1.0), 1.0, 1e-12);
  EXPECT_DOUBLE_EQ(kiln::perlin_shape(0.0, PerlinMode::norm, 1.0, 2.0), 0.25);
  // Amplified values clamp instead of wrapping around.
  EXPECT_DOUBLE_EQ(kiln::perlin_shape(0.9, PerlinMode::norm, 16.0, 1.0), 1.0);
}

PerlinParams small_params() {
  PerlinParams p;
  p.width = 96;
  p.height = 64;
  p.frequency = 3;
  p.seed = 1234;
  return p;
}

TEST(PerlinTexture, SamplesTheFbmAtPixelCentres) {
  PerlinParams p = small_params();
  p.mode = PerlinMode::sin;
  p.gamma = 1.7f;
  const Texture t = kiln::perlin_texture(p);
  for (int y = 0; y < p.height; y += 7)
    for (int x = 0; x < p.width; x += 5) {
      const double n = kiln::perlin_fbm((x + 0.5) / p.width, (y + 0.5) / p.height, p.frequency,
                                        p.octaves, p.persistence, p.seed);
      const double v = kiln::perlin_shape(n, p.mode, p.amplify, p.gamma);
      ASSERT_EQ(t.pixel(x, y)[0], kiln::to_unorm16(float(v))) << x << "," << y;
    }
}

TEST(PerlinTexture, DeterministicForASeed) {
  const Texture a = kiln::perlin_texture(small_params());
  const Texture b = kiln::perlin_texture(small_params());
  EXPECT_EQ(a.rgba, b.rgba);
}

TEST(PerlinTexture, DiffersBetweenSeeds) {
  PerlinParams p = small_params();
  const Texture a = kiln::perlin_texture(p);
  p.seed = 1235;
  const Texture b = kiln::perlin_texture(p);
  size_t differing = 0;
  for (size_t i = 0; i < a.rgba.size(); i += 4) differing += a.rgba[i] != b.rgba[i];
  EXPECT_GT(differing, a.rgba.size() / 4 * 9 / 10);
}

TEST(PerlinTexture, TilesSeamlessly) {
  for (int octaves : {1, 4, 7}) {
    PerlinParams p = small_params();
    p.octaves = octaves;
    p.amplify = 2.0f;
    const Texture t = kiln::perlin_texture(p);
    for (bool vertical : {false, true}) {
      auto [seam, inner] = seam_and_neighbour_difference(t, vertical);
      EXPECT_GT(inner, 0.0);
      EXPECT_LT(seam, 1.5 * inner) << "octaves " << octaves << " vertical " << vertical;
    }
  }
}

TEST(PerlinTexture, UsesADecentRange) {
  PerlinParams p;  // the op's defaults
  const Texture t = kiln::perlin_texture(p);
  double lo = 1.0, hi = 0.0, sum = 0.0, sum2 = 0.0;
  for (int y = 0; y < t.height; ++y)
    for (int x = 0; x < t.width; ++x) {
      const double v = red(t, x, y);
      lo = std::min(lo, v);
      hi = std::max(hi, v);
      sum += v;
      sum2 += v * v;
    }
  const double n = double(t.width) * t.height;
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.5, 0.1);
  EXPECT_GT(sd, 0.08);
  EXPECT_LT(lo, 0.25);
  EXPECT_GT(hi, 0.75);
}

TEST(PerlinTexture, LerpsBetweenTheColours) {
  PerlinParams p = small_params();
  p.color_a = {1.0f, 0.2f, 0.0f, 1.0f};
  p.color_b = {0.0f, 0.2f, 1.0f, 0.5f};
  const Texture t = kiln::perlin_texture(p);
  for (int y = 0; y < t.height; ++y)
    for (int x = 0; x < t.width; ++x) {
      const uint16_t* px = t.pixel(x, y);
      EXPECT_NEAR(int(px[0]) + int(px[2]), 65535, 1);
      EXPECT_EQ(px[1], kiln::to_unorm16(0.2f));
      EXPECT_GE(px[3], kiln::to_unorm16(0.5f));
    }
}

TEST(PerlinTexture, IndependentOfThreadCount) {
  PerlinParams p = small_params();
  p.height = 203;  // not a multiple of the row grain
  const Texture parallel =
      kiln::test::on_threads(kiln::test::kManyThreads, [&] { return kiln::perlin_texture(p); });
  const Texture serial = kiln::test::on_threads(1, [&] { return kiln::perlin_texture(p); });
  EXPECT_EQ(parallel.rgba, serial.rgba);
}

TEST(PerlinOp, MatchesTheCoreWithItsParameters) {
  auto tex = run_texture_op("texture.perlin", {{"width", 40},
                                               {"height", 24},
                                               {"frequency", 2},
                                               {"octaves", 3},
                                               {"persistence", 0.7},
                                               {"seed", 99},
                                               {"mode", "abs_sin"},
                                               {"amplify", 1.5},
                                               {"gamma", 0.8},
                                               {"color_a", {0.1, 0.2, 0.3, 1.0}},
                                               {"color_b", {0.9, 0.8, 0.7, 1.0}}});
  ASSERT_TRUE(tex);
  PerlinParams p;
  p.width = 40;
  p.height = 24;
  p.frequency = 2;
  p.octaves = 3;
  p.persistence = 0.7f;
  p.seed = 99;
  p.mode = PerlinMode::abs_sin;
  p.amplify = 1.5f;
  p.gamma = 0.8f;
  p.color_a = {0.1f, 0.2f, 0.3f, 1.0f};
  p.color_b = {0.9f, 0.8f, 0.7f, 1.0f};
  EXPECT_EQ(tex->rgba, kiln::perlin_texture(p).rgba);
}

TEST(PerlinOp, DefaultsGiveA256SquareTexture) {
  auto tex = run_texture_op("texture.perlin", nlohmann::json::object());
  ASSERT_TRUE(tex);
  EXPECT_EQ(tex->width, 256);
  EXPECT_EQ(tex->height, 256);
  EXPECT_EQ(tex->rgba, kiln::perlin_texture(PerlinParams{}).rgba);
}

}  // namespace
