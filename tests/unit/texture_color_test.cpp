#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <random>
#include <variant>

#include <gtest/gtest.h>

#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "baker/texture/color_ops.h"
#include "support/op_harness.h"
#include "support/texture_fixtures.h"
#include "support/threads.h"

namespace {

using kiln::test::max_abs_difference;

using kiln::ColorMode;
using kiln::HscbParams;
using kiln::LevelsParams;
using kiln::Texture;

using kiln::test::random_texture;

Texture colored(Texture t, ColorMode mode, glm::vec4 c, float amount = 1.0f) {
  kiln::color_texture(t, mode, c, amount);
  return t;
}

Texture hscb(Texture t, const HscbParams& p) {
  kiln::hscb_texture(t, p);
  return t;
}

Texture levels(Texture t, const LevelsParams& p) {
  kiln::levels_texture(t, p);
  return t;
}

Texture run_in(const std::string& op, const nlohmann::json& params, const Texture& in) {
  kiln::test::TestInputs inputs;
  inputs.add("in", std::make_shared<Texture>(in));
  return *std::get<std::shared_ptr<Texture>>(kiln::test::run_op(op, params, inputs));
}

TEST(Color, InvertTwiceIsIdentity) {
  const Texture t = random_texture(31, 17, 1);
  const Texture once = colored(t, ColorMode::invert, {});
  EXPECT_NE(once.rgba, t.rgba);
  EXPECT_EQ(colored(once, ColorMode::invert, {}).rgba, t.rgba);
  for (size_t i = 3; i < t.rgba.size(); i += 4) EXPECT_EQ(once.rgba[i], t.rgba[i]);
}

TEST(Color, NeutralOperandsAreIdentity) {
  const Texture t = random_texture(23, 19, 2);
  EXPECT_EQ(colored(t, ColorMode::mul, glm::vec4(1.0f)).rgba, t.rgba);
  EXPECT_EQ(colored(t, ColorMode::add, glm::vec4(0.0f, 0.0f, 0.0f, 1.0f)).rgba, t.rgba);
  EXPECT_EQ(colored(t, ColorMode::sub, glm::vec4(0.0f, 0.0f, 0.0f, 1.0f)).rgba, t.rgba);
  EXPECT_EQ(colored(t, ColorMode::scale, {}, 1.0f).rgba, t.rgba);
}

TEST(Color, AddThenSubReturnsUnclippedValues) {
  Texture t(64, 1);
  for (int x = 0; x < 64; ++x)
    for (int k = 0; k < 4; ++k) t.pixel(x, 0)[k] = uint16_t(x * 500);
  const glm::vec4 c(0.25f, 0.5f, 0.125f, 1.0f);
  const Texture back = colored(colored(t, ColorMode::add, c), ColorMode::sub, c);
  EXPECT_LE(max_abs_difference(back, t), 1);
}

TEST(Color, GrayUsesRec709WeightsAndIsIdempotent) {
  Texture t(3, 1);
  const uint16_t prim[3][4] = {{65535, 0, 0, 7}, {0, 65535, 0, 8}, {0, 0, 65535, 9}};
  for (int x = 0; x < 3; ++x) std::copy(prim[x], prim[x] + 4, t.pixel(x, 0));
  const Texture g = colored(t, ColorMode::gray, {});
  const double w[3] = {0.2126, 0.7152, 0.0722};
  for (int x = 0; x < 3; ++x) {
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(g.pixel(x, 0)[k], w[x] * 65535.0, 0.5) << x;
    EXPECT_EQ(g.pixel(x, 0)[3], prim[x][3]);
  }
  const Texture r = colored(random_texture(16, 16, 3), ColorMode::gray, {});
  EXPECT_EQ(colored(r, ColorMode::gray, {}).rgba, r.rgba);
}

TEST(Color, MulScalesAlphaOthersKeepIt) {
  const Texture t = random_texture(8, 8, 4);
  const Texture m = colored(t, ColorMode::mul, glm::vec4(1.0f, 1.0f, 1.0f, 0.0f));
  const Texture s = colored(t, ColorMode::scale, {}, 0.5f);
  for (size_t i = 0; i < t.rgba.size(); i += 4) {
    EXPECT_EQ(m.rgba[i + 3], 0);
    EXPECT_EQ(m.rgba[i], t.rgba[i]);
    EXPECT_EQ(s.rgba[i + 3], t.rgba[i + 3]);
  }
}

TEST(Hscb, IdentityIsExact) {
  const Texture t = random_texture(41, 29, 5);
  EXPECT_EQ(hscb(t, HscbParams{}).rgba, t.rgba);
  EXPECT_EQ(run_in("texture.hscb", nlohmann::json::object(), t).rgba, t.rgba);
}

TEST(Hscb, FullHueTurnIsIdentityWithinOneStep) {
  const Texture t = random_texture(41, 29, 6);
  const Texture turned = hscb(t, HscbParams{360.0f, 1.0f, 1.0f, 0.0f});
  EXPECT_LE(max_abs_difference(turned, t), 1);
  // Two half turns in opposite directions as well, through the op's range.
  const Texture there = run_in("texture.hscb", {{"hue", 180.0}}, t);
  EXPECT_GT(max_abs_difference(there, t), 1000);
  EXPECT_LE(max_abs_difference(run_in("texture.hscb", {{"hue", -180.0}}, there), t), 2);
}

TEST(Hscb, HueRotatesPrimaries) {
  Texture t(1, 1);
  t.pixel(0, 0)[0] = 65535;
  t.pixel(0, 0)[3] = 1234;
  const Texture g = hscb(t, HscbParams{120.0f, 1.0f, 1.0f, 0.0f});
  EXPECT_EQ(g.pixel(0, 0)[0], 0);
  EXPECT_EQ(g.pixel(0, 0)[1], 65535);
  EXPECT_EQ(g.pixel(0, 0)[2], 0);
  EXPECT_EQ(g.pixel(0, 0)[3], 1234);
}

TEST(Hscb, ZeroSaturationIsGreyAndZeroContrastIsMidGrey) {
  const Texture t = random_texture(16, 16, 7);
  const Texture g = hscb(t, HscbParams{0.0f, 0.0f, 1.0f, 0.0f});
  const Texture flat = hscb(t, HscbParams{0.0f, 1.0f, 0.0f, 0.0f});
  for (size_t i = 0; i < t.rgba.size(); i += 4) {
    EXPECT_EQ(g.rgba[i], g.rgba[i + 1]);
    EXPECT_EQ(g.rgba[i], g.rgba[i + 2]);
    // HSV value is the largest channel.
    EXPECT_EQ(g.rgba[i], std::max({t.rgba[i], t.rgba[i + 1], t.rgba[i + 2]}));
    for (int k = 0; k < 3; ++k) EXPECT_EQ(flat.rgba[i + k], 32768);
    EXPECT_EQ(flat.rgba[i + 3], t.rgba[i + 3]);
  }
}

TEST(Hscb, IndependentOfThreadCount) {
  const Texture t = random_texture(133, 71, 8);
  const HscbParams p{37.0f, 1.7f, 1.3f, -0.1f};
  Texture one, two;
  kiln::test::on_threads(1, [&] { one = hscb(t, p); });
  kiln::test::on_threads(kiln::test::kManyThreads, [&] { two = hscb(t, p); });
  EXPECT_EQ(one.rgba, two.rgba);
}

TEST(Levels, IdentityIsExact) {
  const Texture t = random_texture(37, 21, 9);
  EXPECT_EQ(levels(t, LevelsParams{}).rgba, t.rgba);
  EXPECT_EQ(run_in("texture.levels", nlohmann::json::object(), t).rgba, t.rgba);
}

TEST(Levels, InputBlackBecomesOutputBlackAndWhiteBecomesWhite) {
  const LevelsParams p{0.2f, 0.7f, 1.8f, 0.1f, 0.9f};
  Texture t(256, 1);
  for (int x = 0; x < 256; ++x)
    for (int k = 0; k < 4; ++k) t.pixel(x, 0)[k] = uint16_t(x * 257);
  const Texture l = levels(t, p);
  for (int x = 0; x < 256; ++x) {
    const float v = x / 255.0f;
    if (v <= 0.2f) {
      EXPECT_EQ(l.pixel(x, 0)[0], kiln::to_unorm16(0.1f)) << x;
    }
    if (v >= 0.7f) {
      EXPECT_EQ(l.pixel(x, 0)[1], kiln::to_unorm16(0.9f)) << x;
    }
    if (x > 0) {
      EXPECT_GE(l.pixel(x, 0)[2], l.pixel(x - 1, 0)[2]) << x;
    }
    EXPECT_EQ(l.pixel(x, 0)[3], t.pixel(x, 0)[3]);
  }
  // Gamma above 1 lifts the midtones.
  EXPECT_GT(levels(t, LevelsParams{0.0f, 1.0f, 2.0f, 0.0f, 1.0f}).pixel(128, 0)[0],
            t.pixel(128, 0)[0]);
}

TEST(Levels, InvertedOutputRangeInverts) {
  const Texture t = random_texture(16, 8, 10);
  EXPECT_EQ(levels(t, LevelsParams{0.0f, 1.0f, 1.0f, 1.0f, 0.0f}).rgba,
            colored(t, ColorMode::invert, {}).rgba);
}

TEST(Levels, EmptyInputRangeIsAnError) {
  const Texture t = random_texture(4, 4, 11);
  try {
    run_in("texture.levels", {{"in_black", 0.6}, {"in_white", 0.6}}, t);
    FAIL() << "expected OpError";
  } catch (const kiln::OpError& e) {
    EXPECT_EQ(e.param(), "in_white");
  }
}

TEST(ColorOps, SpecsHaveDefaultsRangesAndDocs) {
  for (const char* name : {"texture.color", "texture.hscb", "texture.levels"}) {
    const kiln::OpSpec* spec = kiln::Registry::global().find(name);
    ASSERT_NE(spec, nullptr) << name;
    EXPECT_EQ(spec->version, 1);
    EXPECT_FALSE(spec->doc.empty());
    ASSERT_EQ(spec->inputs.size(), 1u);
    EXPECT_EQ(spec->inputs[0].name, "in");
    for (const kiln::ParamSpec& p : spec->params) {
      EXPECT_FALSE(p.default_value.is_null()) << p.name;
      EXPECT_FALSE(p.doc.empty()) << p.name;
      EXPECT_TRUE((p.min && p.max) || !p.values.empty()) << p.name;
    }
  }
}

TEST(ColorOps, ColorRunsInPlaceThroughTheRegistry) {
  const Texture original = random_texture(24, 16, 12);
  auto input = std::make_shared<Texture>(original);
  const Texture* address = input.get();
  kiln::test::TestInputs inputs;
  inputs.add("in", input, {1, 2});
  input.reset();
  auto out = std::get<std::shared_ptr<Texture>>(
      kiln::test::run_op("texture.color", {{"mode", "invert"}}, inputs, "inv"));
  EXPECT_EQ(out.get(), address);
  EXPECT_EQ(out->rgba, colored(original, ColorMode::invert, {}).rgba);
  // Defaults (mul by opaque white) change nothing.
  EXPECT_EQ(run_in("texture.color", nlohmann::json::object(), original).rgba, original.rgba);
}

}  // namespace
