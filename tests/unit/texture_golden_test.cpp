// Golden images: a few small op results compared with PNGs kept in
// tests/data/golden/, within one 8-bit step per channel. They catch changes
// of an op's output that its property tests allow; such a change needs a new
// op version and regenerated goldens:
//   KILN_UPDATE_GOLDEN=1 build/tests/texture_golden_test
#include <cstdlib>
#include <filesystem>
#include <string>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include "formats/image/png.h"
#include "support/op_harness.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;

struct Golden {
  const char* name;  // file name without .png
  const char* op;
  const char* params;  // JSON overrides; width and height are set to 64
  const char* input;   // optional texture input: another golden's name, or ""
};

// Each case names the op version it was made with in its file name, so a
// version bump shows up as a missing golden.
const Golden kGoldens[] = {
    {"perlin_v1", "texture.perlin", R"({"seed": 5, "octaves": 5})", ""},
    {"perlin_abs_v1", "texture.perlin", R"({"seed": 9, "mode": "abs", "frequency": 2})", ""},
    {"blur_v2", "texture.blur", R"({"radius": [2.5, 1.0]})", "perlin_v1"},
    {"cells_v1", "texture.cells", R"({"points": 12, "seed": 4, "mode": "f2_f1"})", ""},
    {"bricks_v1", "texture.bricks", R"({"count_x": 3, "count_y": 6, "seed": 1})", ""},
    {"normals_v1", "texture.normals", R"({"strength": 4})", "perlin_v1"},
    {"twirl_v1", "texture.twirl", R"({"angle": 120})", "bricks_v1"},
};

fs::path golden_path(const std::string& name) {
  return fs::path(KILN_TEST_DATA) / "golden" / (name + ".png");
}

Texture read_png(const fs::path& path) {
  auto in = OIIO::ImageInput::open(path.string());
  if (!in) return {};
  const OIIO::ImageSpec& spec = in->spec();
  Texture t(spec.width, spec.height);
  std::vector<uint8_t> px(size_t(spec.width) * spec.height * 4);
  in->read_image(0, 0, 0, 4, OIIO::TypeDesc::UINT8, px.data());
  for (size_t i = 0; i < px.size(); ++i) t.rgba[i] = uint16_t(px[i] * 257);
  return t;
}

Texture make(const Golden& g) {
  test::TestInputs inputs;
  if (*g.input) {
    for (const Golden& other : kGoldens)
      if (std::string(other.name) == g.input)
        inputs.add("in", std::make_shared<Texture>(make(other)));
  }
  nlohmann::json params = nlohmann::json::parse(g.params);
  const OpSpec* spec = Registry::global().find(g.op);
  if (spec && spec->find_param("width")) {
    params["width"] = 64;
    params["height"] = 64;
  }
  return *std::get<std::shared_ptr<Texture>>(test::run_op(g.op, params, inputs));
}

class TextureGolden : public ::testing::TestWithParam<Golden> {};

TEST_P(TextureGolden, MatchesTheStoredImageWithinOneStep) {
  const Golden& g = GetParam();
  Texture got = make(g);
  if (std::getenv("KILN_UPDATE_GOLDEN")) {
    write_png_rgba8(golden_path(g.name), got.rgba.data(), got.width, got.height);
    GTEST_SKIP() << "wrote " << golden_path(g.name);
  }
  Texture want = read_png(golden_path(g.name));
  ASSERT_EQ(want.width, got.width) << "missing or resized golden " << golden_path(g.name);
  ASSERT_EQ(want.height, got.height);
  int worst = 0;
  for (size_t i = 0; i < got.rgba.size(); ++i) {
    int a = (got.rgba[i] * 255 + 32767) / 65535, b = want.rgba[i] / 257;
    worst = std::max(worst, std::abs(a - b));
  }
  EXPECT_LE(worst, 1) << g.name << ": largest channel difference " << worst << "/255";
}

// A golden shows one version of its op: when the op's version goes up, its
// golden must be made again under the new name, so an output change cannot
// keep passing against an image of the old output (nor a stale image pass
// under a new version).
TEST(TextureGoldenNames, SuffixIsTheOpsCurrentVersion) {
  for (const Golden& g : kGoldens) {
    const std::string name = g.name;
    const size_t at = name.rfind("_v");
    ASSERT_NE(at, std::string::npos) << name << " does not end in _v<op version>";
    const OpSpec* spec = Registry::global().find(g.op);
    ASSERT_NE(spec, nullptr) << g.op;
    EXPECT_EQ(name.substr(at + 2), std::to_string(spec->version))
        << name << " was made with another version of " << g.op << " (now version " << spec->version
        << "): regenerate it under the new name";
  }
}

// Every image in tests/data/golden/ belongs to a case: a golden left behind
// by a version bump would otherwise sit there untested.
TEST(TextureGoldenNames, EveryStoredImageIsACase) {
  for (const fs::directory_entry& e : fs::directory_iterator(golden_path("x").parent_path())) {
    const std::string stem = e.path().stem().string();
    bool known = false;
    for (const Golden& g : kGoldens) known = known || stem == g.name;
    EXPECT_TRUE(known) << e.path() << " is no golden case's image: remove it";
  }
}

INSTANTIATE_TEST_SUITE_P(Ops, TextureGolden, ::testing::ValuesIn(kGoldens),
                         [](const auto& info) { return std::string(info.param.name); });

}  // namespace
}  // namespace kiln
