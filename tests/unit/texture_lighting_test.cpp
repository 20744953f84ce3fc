#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <random>
#include <variant>

#include <gtest/gtest.h>

#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "baker/texture/lighting.h"
#include "baker/texture/normals.h"
#include "baker/texture/sharpen.h"
#include "support/op_harness.h"
#include "support/texture_fixtures.h"
#include "support/threads.h"

namespace {

using kiln::Texture;

using kiln::test::random_texture;

Texture grey(int w, int h, uint16_t v) {
  Texture t(w, h);
  for (size_t i = 0; i < t.rgba.size(); ++i) t.rgba[i] = i % 4 == 3 ? 65535 : v;
  return t;
}

// A smooth height map with whole periods over the texture, so it tiles.
Texture tiling_heights(int w, int h) {
  Texture t(w, h);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double v = 0.5 + 0.25 * std::sin(2 * M_PI * 2 * x / w) * std::cos(2 * M_PI * 3 * y / h);
      uint16_t* p = t.pixel(x, y);
      p[0] = p[1] = p[2] = kiln::to_unorm16(float(v));
      p[3] = 65535;
    }
  return t;
}

kiln::Value tex_value(const Texture& t) {
  return std::make_shared<Texture>(t);
}

Texture run_tex(const std::string& op, const nlohmann::json& params, kiln::test::TestInputs& in) {
  return *std::get<std::shared_ptr<Texture>>(kiln::test::run_op(op, params, in));
}

void expect_spec_complete(const char* name) {
  const kiln::OpSpec* spec = kiln::Registry::global().find(name);
  ASSERT_NE(spec, nullptr) << name;
  EXPECT_GE(spec->version, 1);
  EXPECT_FALSE(spec->doc.empty());
  for (const kiln::ParamSpec& p : spec->params) {
    EXPECT_FALSE(p.default_value.is_null()) << p.name;
    EXPECT_FALSE(p.doc.empty()) << p.name;
    EXPECT_TRUE((p.min && p.max) || !p.values.empty()) << p.name;
  }
}

TEST(Normals, FlatHeightMapPointsStraightOut) {
  for (uint16_t v : {uint16_t(0), uint16_t(20000), uint16_t(65535)}) {
    const Texture n = kiln::height_to_normals(grey(13, 7, v), {});
    for (size_t i = 0; i < n.rgba.size(); i += 4) {
      EXPECT_NEAR(n.rgba[i], 32768, 1);
      EXPECT_NEAR(n.rgba[i + 1], 32768, 1);
      EXPECT_EQ(n.rgba[i + 2], 65535);
      EXPECT_EQ(n.rgba[i + 3], 65535);
    }
  }
}

TEST(Normals, RampRisingToTheRightLeansToMinusX) {
  // Height rises with x: the surface faces left, so n.x < 0 (below 32768) and
  // n.y stays 0. Clamped edges, since a ramp does not tile.
  Texture t(32, 8);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 32; ++x) {
      uint16_t* p = t.pixel(x, y);
      p[0] = p[1] = p[2] = uint16_t(1000 * x);
      p[3] = 65535;
    }
  kiln::NormalParams p;
  p.edges = kiln::Edges::clamp;
  const Texture n = kiln::height_to_normals(t, p);
  for (int y = 0; y < 8; ++y)
    for (int x = 1; x < 31; ++x) {
      EXPECT_LT(n.pixel(x, y)[0], 32768 - 1000) << x;
      EXPECT_NEAR(n.pixel(x, y)[1], 32768, 1) << x;
    }
  // Rising towards the top of the image (height falls with the row index)
  // leans the normals to -Y: green below 0.5.
  Texture up(8, 32);
  for (int y = 0; y < 32; ++y)
    for (int x = 0; x < 8; ++x) {
      uint16_t* q = up.pixel(x, y);
      q[0] = q[1] = q[2] = uint16_t(1000 * (31 - y));
      q[3] = 65535;
    }
  const Texture nu = kiln::height_to_normals(up, p);
  EXPECT_LT(nu.pixel(4, 16)[1], 32768 - 1000);
  EXPECT_NEAR(nu.pixel(4, 16)[0], 32768, 1);
}

TEST(Normals, TilingHeightsGiveTilingNormals) {
  const Texture n = kiln::height_to_normals(tiling_heights(64, 48), {});
  // The seam (last column to first) differs no more than typical neighbours.
  double seam = 0, inner = 0;
  for (int y = 0; y < 48; ++y)
    for (int k = 0; k < 3; ++k) {
      seam += std::abs(int(n.pixel(63, y)[k]) - n.pixel(0, y)[k]);
      inner += std::abs(int(n.pixel(31, y)[k]) - n.pixel(32, y)[k]);
    }
  EXPECT_LE(seam, inner * 1.5 + 48 * 3 * 2);
  double vseam = 0, vinner = 0;
  for (int x = 0; x < 64; ++x)
    for (int k = 0; k < 3; ++k) {
      vseam += std::abs(int(n.pixel(x, 47)[k]) - n.pixel(x, 0)[k]);
      vinner += std::abs(int(n.pixel(x, 23)[k]) - n.pixel(x, 24)[k]);
    }
  EXPECT_LE(vseam, vinner * 1.5 + 64 * 3 * 2);
  // Shifting the height map by whole pixels shifts the normals exactly.
  const Texture h = tiling_heights(64, 48);
  Texture shifted(64, 48);
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x)
      std::copy(h.pixel((x + 5) % 64, y), h.pixel((x + 5) % 64, y) + 4, shifted.pixel(x, y));
  const Texture ns = kiln::height_to_normals(shifted, {});
  for (int y = 0; y < 48; ++y)
    for (int x = 0; x < 64; ++x)
      for (int k = 0; k < 4; ++k) ASSERT_EQ(ns.pixel(x, y)[k], n.pixel((x + 5) % 64, y)[k]);
}

TEST(Normals, RedSourceIgnoresGreenAndBlue) {
  Texture t = random_texture(16, 16, 4);
  for (size_t i = 0; i < t.rgba.size(); i += 4) t.rgba[i] = 30000;
  kiln::NormalParams p;
  p.source = kiln::HeightSource::red;
  const Texture n = kiln::height_to_normals(t, p);
  for (size_t i = 0; i < n.rgba.size(); i += 4) EXPECT_EQ(n.rgba[i + 2], 65535);
}

TEST(Normals, IndependentOfThreadCount) {
  const Texture t = random_texture(97, 131, 8);
  Texture a, b;
  kiln::test::on_threads(1, [&] { a = kiln::height_to_normals(t, {}); });
  kiln::test::on_threads(kiln::test::kManyThreads, [&] { b = kiln::height_to_normals(t, {}); });
  EXPECT_EQ(a.rgba, b.rgba);
}

TEST(Light, FromStraightAboveOnFlatNormalsIsUniform) {
  const Texture flat = kiln::height_to_normals(grey(20, 10, 0), {});
  kiln::Light l;
  l.type = kiln::LightType::directional;
  l.direction = {0, 0, -1};
  const Texture lit = kiln::light_normals(flat, l);
  for (size_t i = 0; i < lit.rgba.size(); ++i) EXPECT_EQ(lit.rgba[i], 65535) << i;
  l.color = glm::vec3(0.5f);
  const Texture half = kiln::light_normals(flat, l);
  for (size_t i = 0; i < half.rgba.size(); i += 4) EXPECT_EQ(half.rgba[i], half.rgba[0]);
  EXPECT_NEAR(half.rgba[0], 32768, 1);  // linear 0.5 * colour: sRGB round trip of 0.5
}

TEST(Light, DirectionalIntensityFollowsNDotL) {
  // Normals at several tilts about Y; a light from 60 degrees off vertical.
  Texture n(8, 1);
  const glm::vec3 to_light = glm::normalize(glm::vec3(std::sin(1.0f), 0.0f, std::cos(1.0f)));
  std::vector<glm::vec3> normals;
  for (int x = 0; x < 8; ++x) {
    const float a = -1.4f + 0.4f * x;
    const glm::vec3 v(std::sin(a), 0.0f, std::cos(a));
    normals.push_back(v);
    uint16_t* p = n.pixel(x, 0);
    for (int k = 0; k < 3; ++k) p[k] = kiln::to_unorm16(v[k] * 0.5f + 0.5f);
    p[3] = 65535;
  }
  kiln::Light l;
  l.direction = -to_light;
  const Texture lit = kiln::light_normals(n, l);
  for (int x = 0; x < 8; ++x) {
    const float want = std::max(0.0f, glm::dot(normals[x], to_light));
    const float got = kiln::srgb_to_linear(kiln::from_unorm16(lit.pixel(x, 0)[0]));
    EXPECT_NEAR(got, want, 2e-3f) << x;
  }
}

TEST(Light, SpotLightsInsideTheConeOnly) {
  const Texture flat = kiln::height_to_normals(grey(64, 64, 0), {});
  kiln::Light l;
  l.type = kiln::LightType::spot;
  l.position = {0.5f, 0.5f, 0.5f};
  l.direction = {0, 0, -1};
  l.cone_angle = 20.0f;
  l.softness = 0.0f;
  const Texture lit = kiln::light_normals(flat, l);
  EXPECT_GT(lit.pixel(32, 32)[0], 60000);
  EXPECT_EQ(lit.pixel(0, 0)[0], 0);
  EXPECT_EQ(lit.pixel(63, 32)[0], 0);
}

TEST(Bump, WhiteLightFromAboveKeepsTheColourWithoutSpecular) {
  const Texture colour = random_texture(16, 12, 5);
  Texture out = colour;
  kiln::bump_texture(out, kiln::height_to_normals(grey(16, 12, 0), {}), kiln::Light{},
                     kiln::Specular{});
  for (size_t i = 0; i < out.rgba.size(); ++i) EXPECT_NEAR(out.rgba[i], colour.rgba[i], 2) << i;
}

TEST(Bump, SpecularBrightensWhereTheHalfVectorMeetsTheNormal) {
  const Texture flat = kiln::height_to_normals(grey(8, 8, 0), {});
  Texture dark = grey(8, 8, 0);
  kiln::Specular s;
  s.color = glm::vec3(1.0f);
  kiln::bump_texture(dark, flat, kiln::Light{}, s);
  EXPECT_EQ(dark.pixel(3, 3)[0], 65535);  // light, view and normal all along +Z
}

TEST(LightingOps, SpecsAreComplete) {
  expect_spec_complete("texture.normals");
  expect_spec_complete("texture.light");
  expect_spec_complete("texture.bump");
  expect_spec_complete("texture.sharpen");
}

TEST(LightingOps, RunThroughTheRegistry) {
  kiln::test::TestInputs hin;
  hin.add("in", tex_value(tiling_heights(32, 32)));
  const Texture n = run_tex("texture.normals", {{"strength", 4.0}}, hin);
  kiln::NormalParams p;
  p.strength = 4.0f;
  EXPECT_EQ(n.rgba, kiln::height_to_normals(tiling_heights(32, 32), p).rgba);

  kiln::test::TestInputs lin;
  lin.add("normals", tex_value(n));
  const Texture lit =
      run_tex("texture.light", {{"type", "point"}, {"position", {0.2, 0.8, 0.5}}}, lin);
  EXPECT_EQ(lit.width, 32);

  kiln::test::TestInputs bin;
  bin.add("in", tex_value(grey(32, 32, 40000)));
  bin.add("normals", tex_value(n));
  const Texture bumped = run_tex("texture.bump", {{"specular", {1, 1, 1, 1}}}, bin);
  EXPECT_EQ(bumped.height, 32);
}

TEST(LightingOps, ErrorsNameTheProblem) {
  kiln::test::TestInputs lin;
  lin.add("normals", tex_value(grey(4, 4, 32768)));
  try {
    kiln::test::run_op("texture.light", {{"direction", {0, 0, 0}}}, lin);
    FAIL() << "expected OpError";
  } catch (const kiln::OpError& e) {
    EXPECT_EQ(e.param(), "direction");
  }
  kiln::test::TestInputs bin;
  bin.add("in", tex_value(grey(4, 4, 1)));
  bin.add("normals", tex_value(grey(5, 4, 32768)));
  try {
    kiln::test::run_op("texture.bump", {}, bin);
    FAIL() << "expected OpError";
  } catch (const kiln::OpError& e) {
    EXPECT_NE(std::string(e.what()).find("normals"), std::string::npos);
  }
}

TEST(Sharpen, AmountZeroIsIdentity) {
  const Texture t = random_texture(23, 17, 2);
  Texture s = t;
  kiln::sharpen_texture(s, {0.0f, 3.0f, kiln::Edges::wrap});
  EXPECT_EQ(s.rgba, t.rgba);
  kiln::test::TestInputs in;
  in.add("in", tex_value(t));
  EXPECT_EQ(run_tex("texture.sharpen", {{"amount", 0.0}}, in).rgba, t.rgba);
}

TEST(Sharpen, ConstantImageStaysConstant) {
  Texture t(19, 11);
  for (size_t i = 0; i < t.rgba.size(); ++i) t.rgba[i] = uint16_t(1000 + 20000 * (i % 4));
  for (float amount : {0.5f, 2.0f, 20.0f}) {
    Texture s = t;
    kiln::sharpen_texture(s, {amount, 4.5f, kiln::Edges::clamp});
    EXPECT_EQ(s.rgba, t.rgba) << amount;
  }
}

TEST(Sharpen, IncreasesContrastAtAnEdgeAndKeepsAlpha) {
  Texture t(32, 4);
  for (int y = 0; y < 4; ++y)
    for (int x = 0; x < 32; ++x)
      for (int k = 0; k < 4; ++k) t.pixel(x, y)[k] = k == 3 ? 12345 : (x < 16 ? 20000 : 40000);
  Texture s = t;
  kiln::sharpen_texture(s, {1.0f, 2.0f, kiln::Edges::clamp});
  EXPECT_LT(s.pixel(15, 1)[0], 20000);
  EXPECT_GT(s.pixel(16, 1)[0], 40000);
  for (size_t i = 3; i < s.rgba.size(); i += 4) EXPECT_EQ(s.rgba[i], 12345);
}

TEST(Sharpen, IndependentOfThreadCount) {
  const Texture t = random_texture(77, 53, 12);
  Texture a = t, b = t;
  kiln::test::on_threads(1, [&] { kiln::sharpen_texture(a, {1.5f, 2.5f, kiln::Edges::wrap}); });
  kiln::test::on_threads(kiln::test::kManyThreads, [&] {
    kiln::sharpen_texture(b, {1.5f, 2.5f, kiln::Edges::wrap});
  });
  EXPECT_EQ(a.rgba, b.rgba);
}

}  // namespace
