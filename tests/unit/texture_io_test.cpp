#include <cstdint>
#include <filesystem>
#include <fstream>
#include <memory>
#include <random>
#include <string>
#include <variant>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "baker/texture/import.h"
#include "baker/texture/text.h"
#include "support/op_harness.h"
#include "support/temp_dir.h"
#include "support/threads.h"

namespace {

namespace OIIO = OIIO_NAMESPACE;
using kiln::Texture;

const char* kFont = "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf";

template <class T>
void write_image(const std::filesystem::path& path, int w, int h, int nc, OIIO::TypeDesc type,
                 const std::vector<T>& px) {
  auto out = OIIO::ImageOutput::create(path.string());
  ASSERT_TRUE(out) << OIIO::geterror();
  OIIO::ImageSpec spec(w, h, nc, type);
  // The values are written as given; PNG would otherwise un-premultiply them.
  spec.attribute("oiio:UnassociatedAlpha", 1);
  ASSERT_TRUE(out->open(path.string(), spec)) << out->geterror();
  ASSERT_TRUE(out->write_image(type, px.data())) << out->geterror();
  ASSERT_TRUE(out->close());
}

template <class T>
std::vector<T> random_pixels(size_t n, uint32_t seed, int max) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> dist(0, max);
  std::vector<T> v(n);
  for (T& x : v) x = T(dist(rng));
  return v;
}

Texture run_tex(const std::string& op, const nlohmann::json& params) {
  kiln::test::TestInputs none;
  return *std::get<std::shared_ptr<Texture>>(kiln::test::run_op(op, params, none));
}

std::string op_error_param(const std::string& op, const nlohmann::json& params,
                           std::string* message = nullptr) {
  try {
    run_tex(op, params);
  } catch (const kiln::OpError& e) {
    if (message) *message = e.what();
    return e.param();
  }
  return "<no error>";
}

TEST(Text, DrawsInsideTheExpectedAreaOnly) {
  kiln::TextParams p;
  p.width = 128;
  p.height = 64;
  p.text = "Hi";
  p.font = kFont;
  p.size = 24;
  p.position = {0.25f, 0.5f};
  p.color = glm::vec4(1.0f);
  p.background = glm::vec4(0.0f, 0.0f, 0.0f, 1.0f);
  const Texture t = kiln::render_text_texture(p);
  ASSERT_EQ(t.width, 128);
  ASSERT_EQ(t.height, 64);
  int inside = 0, outside = 0;
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 128; ++x) {
      const bool lit = t.pixel(x, y)[0] != 0;
      EXPECT_EQ(t.pixel(x, y)[3], 65535);
      // "Hi" at 24 px centred on (32, 32) stays within +-24 x +-16 pixels.
      const bool near = std::abs(x - 32) <= 24 && std::abs(y - 32) <= 16;
      if (lit) (near ? inside : outside)++;
    }
  EXPECT_GT(inside, 30);
  EXPECT_EQ(outside, 0);
}

TEST(Text, TextNearTheBorderIsCutOff) {
  kiln::TextParams p;
  p.width = 40;
  p.height = 20;
  p.text = "WWWWWWWW";
  p.font = kFont;
  p.size = 30;
  p.position = {1.0f, 0.0f};
  const Texture t = kiln::render_text_texture(p);
  EXPECT_EQ(t.rgba.size(), size_t(40 * 20 * 4));
}

TEST(Text, IndependentOfThreadCount) {
  kiln::TextParams p;
  p.font = kFont;
  Texture a, b;
  kiln::test::on_threads(1, [&] { a = kiln::render_text_texture(p); });
  kiln::test::on_threads(kiln::test::kManyThreads, [&] { b = kiln::render_text_texture(p); });
  EXPECT_EQ(a.rgba, b.rgba);
}

TEST(TextOp, RunsThroughTheRegistryWithItsDefaultFont) {
  const Texture t = run_tex("texture.text", {{"width", 64},
                                             {"height", 32},
                                             {"text", "A"},
                                             {"color", {1, 0, 0, 1}},
                                             {"background", {0, 0, 1, 1}}});
  int red = 0;
  for (size_t i = 0; i < t.rgba.size(); i += 4) red += t.rgba[i] > 30000;
  EXPECT_GT(red, 10);
  EXPECT_EQ(t.pixel(0, 0)[2], 65535);
  EXPECT_EQ(t.pixel(0, 0)[0], 0);
}

TEST(TextOp, MissingFontNamesTheFontParameter) {
  std::string msg;
  EXPECT_EQ(op_error_param("texture.text", {{"font", "/nonexistent/font.ttf"}}, &msg), "font");
  EXPECT_NE(msg.find("/nonexistent/font.ttf"), std::string::npos);
  kiln::test::TempDir dir;
  const auto bad = dir.write("bad.ttf", "not a font at all");
  EXPECT_EQ(op_error_param("texture.text", {{"font", bad.string()}}), "font");
}

TEST(Import, RoundTripsA16BitTiffExactly) {
  kiln::test::TempDir dir;
  const auto path = dir.path() / "rgba16.tif";
  const std::vector<uint16_t> px = random_pixels<uint16_t>(9 * 5 * 4, 3, 65535);
  write_image(path, 9, 5, 4, OIIO::TypeDesc::UINT16, px);
  const Texture t = kiln::import_image(path);
  EXPECT_EQ(t.width, 9);
  EXPECT_EQ(t.height, 5);
  EXPECT_EQ(t.rgba, px);
}

TEST(Import, WidensAn8BitPngExactly) {
  kiln::test::TempDir dir;
  const auto path = dir.path() / "rgba8.png";
  const std::vector<uint8_t> px = random_pixels<uint8_t>(7 * 6 * 4, 5, 255);
  write_image(path, 7, 6, 4, OIIO::TypeDesc::UINT8, px);
  const Texture t = kiln::import_image(path);
  ASSERT_EQ(t.rgba.size(), px.size());
  // Colour under partial alpha too: nothing is premultiplied.
  for (size_t i = 0; i < px.size(); ++i) ASSERT_EQ(t.rgba[i], px[i] * 257) << i;
}

TEST(Import, GreyBecomesRgbAndMissingAlphaIsOne) {
  kiln::test::TempDir dir;
  const auto grey = dir.path() / "grey.png";
  const std::vector<uint8_t> g = random_pixels<uint8_t>(4 * 3, 7, 255);
  write_image(grey, 4, 3, 1, OIIO::TypeDesc::UINT8, g);
  const Texture tg = kiln::import_image(grey);
  for (size_t i = 0; i < g.size(); ++i) {
    EXPECT_EQ(tg.rgba[i * 4], g[i] * 257);
    EXPECT_EQ(tg.rgba[i * 4 + 1], g[i] * 257);
    EXPECT_EQ(tg.rgba[i * 4 + 2], g[i] * 257);
    EXPECT_EQ(tg.rgba[i * 4 + 3], 65535);
  }
  const auto rgb = dir.path() / "rgb.tif";
  const std::vector<uint16_t> c = random_pixels<uint16_t>(4 * 3 * 3, 9, 65535);
  write_image(rgb, 4, 3, 3, OIIO::TypeDesc::UINT16, c);
  const Texture tc = kiln::import_image(rgb);
  for (size_t i = 0; i < 12; ++i) {
    for (int k = 0; k < 3; ++k) EXPECT_EQ(tc.rgba[i * 4 + k], c[i * 3 + k]);
    EXPECT_EQ(tc.rgba[i * 4 + 3], 65535);
  }
}

TEST(ImportOp, ReadsTheFileThroughTheRegistry) {
  kiln::test::TempDir dir;
  const auto path = dir.path() / "in.png";
  const std::vector<uint8_t> px = random_pixels<uint8_t>(5 * 5 * 4, 11, 255);
  write_image(path, 5, 5, 4, OIIO::TypeDesc::UINT8, px);
  const Texture t = run_tex("texture.import", {{"file", path.string()}});
  EXPECT_EQ(t.rgba, kiln::import_image(path).rgba);
}

TEST(ImportOp, MissingCorruptAndOversizedFilesNameTheFile) {
  kiln::test::TempDir dir;
  std::string msg;
  const std::string missing = (dir.path() / "missing.png").string();
  EXPECT_EQ(op_error_param("texture.import", {{"file", missing}}, &msg), "file");
  EXPECT_NE(msg.find(missing), std::string::npos) << msg;

  const std::vector<uint8_t> noise = random_pixels<uint8_t>(600, 13, 255);
  const auto corrupt = dir.write("corrupt.png", std::string(noise.begin(), noise.end()));
  EXPECT_EQ(op_error_param("texture.import", {{"file", corrupt.string()}}, &msg), "file");
  EXPECT_NE(msg.find(corrupt.string()), std::string::npos) << msg;

  // 8193 x 1: over the limit on one side, yet a tiny file.
  const auto wide = dir.path() / "wide.png";
  write_image(wide, kiln::Limits{}.max_texture_side + 1, 1, 1, OIIO::TypeDesc::UINT8,
              std::vector<uint8_t>(size_t(kiln::Limits{}.max_texture_side + 1), 0));
  EXPECT_EQ(op_error_param("texture.import", {{"file", wide.string()}}, &msg), "file");
  EXPECT_NE(msg.find("8192"), std::string::npos) << msg;
}

TEST(IoOps, SpecsAreComplete) {
  for (const char* name : {"texture.text", "texture.import"}) {
    const kiln::OpSpec* spec = kiln::Registry::global().find(name);
    ASSERT_NE(spec, nullptr) << name;
    EXPECT_EQ(spec->version, 1);
    EXPECT_TRUE(spec->inputs.empty());
    for (const kiln::ParamSpec& p : spec->params) {
      EXPECT_FALSE(p.default_value.is_null()) << p.name;
      EXPECT_FALSE(p.doc.empty()) << p.name;
      EXPECT_TRUE((p.min && p.max) || !p.values.empty() || p.type == kiln::ParamType::String ||
                  p.type == kiln::ParamType::File)
          << p.name;
    }
  }
  EXPECT_TRUE(std::filesystem::is_regular_file(kiln::Registry::global()
                                                   .find("texture.text")
                                                   ->find_param("font")
                                                   ->default_value.get<std::string>()));
}

}  // namespace
