// The caps a project cannot talk its way past (formats/io/limits.h): texture
// sides of every op that makes a texture from parameters, the size and the
// header-declared dimensions of imported images, and the size of fonts. A
// hostile header must be refused before anything of its size is allocated.
#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <new>
#include <string>
#include <variant>
#include <vector>

#include <gtest/gtest.h>

#include "baker/graph/graph.h"
#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "baker/texture/import.h"
#include "formats/io/limits.h"
#include "support/op_harness.h"
#include "support/temp_dir.h"

#include "support/largest_allocation.h"

namespace kiln {
namespace {

namespace fs = std::filesystem;

constexpr size_t kSmallAllocation = size_t(4) << 20;

// 69 bytes: a PNG signature, an IHDR (CRC correct) claiming 100000 x 100000
// 8-bit grey, one tiny IDAT and IEND; 9.3 GiB of pixels if believed.
const fs::path kPngBomb = fs::path(KILN_TEST_DATA) / "hostile/png_bomb_100000.png";

// Runs op `name` with its defaults updated by `overrides` under `limits`;
// returns the OpError's parameter ("<no error>" when it succeeds) and
// message.
std::string op_error(const std::string& name, const nlohmann::json& overrides, const Limits& limits,
                     test::TestInputs& inputs, std::string* message) {
  const OpSpec* spec = Registry::global().find(name);
  if (!spec) return "<no op " + name + ">";
  nlohmann::json params = test::default_params(*spec);
  for (auto it = overrides.begin(); it != overrides.end(); ++it) params[it.key()] = it.value();
  for (const ParamSpec& p : spec->params) {
    std::string error;
    params[p.name] = canonical_param(p, params.at(p.name), error);
    if (params[p.name].is_null()) return "<invalid " + p.name + ": " + error + ">";
  }
  // Temporary files and the system font are named by absolute paths.
  static const ReadScope everything("/", {"/"});
  OpContext ctx(params, inputs, ".", name, everything, limits);
  try {
    spec->run(ctx);
  } catch (const OpError& e) {
    if (message) *message = e.what();
    return e.param();
  }
  return "<no error>";
}

std::string op_error(const std::string& name, const nlohmann::json& overrides, const Limits& limits,
                     std::string* message = nullptr) {
  test::TestInputs none;
  return op_error(name, overrides, limits, none, message);
}

// Every op with a texture side parameter: its width and height reach the
// ceiling, so --max-texture-side can raise the default of 8192.
std::vector<const OpSpec*> sized_texture_ops() {
  std::vector<const OpSpec*> out;
  for (const OpSpec* spec : Registry::global().all())
    if (spec->output == ValueType::texture && spec->find_param("width") &&
        spec->find_param("height"))
      out.push_back(spec);
  return out;
}

TEST(TextureSide, EveryTextureOpAcceptsSidesUpToTheCeiling) {
  const std::vector<const OpSpec*> ops = sized_texture_ops();
  EXPECT_GE(ops.size(), 10u);
  for (const OpSpec* spec : ops) {
    SCOPED_TRACE(spec->name);
    for (const char* side : {"width", "height"}) {
      const ParamSpec* p = spec->find_param(side);
      ASSERT_TRUE(p->max.has_value());
      EXPECT_EQ(*p->max, double(kTextureSideCeiling));
      // The declared default is made within the default cap, and estimated.
      EXPECT_LE(p->default_value.get<int>(), Limits{}.max_texture_side);
    }
    EXPECT_TRUE(bool(spec->estimate)) << "no result estimate for --max-memory";
  }
}

TEST(TextureSide, OverTheCapIsAnErrorOnTheSideNamingTheFlag) {
  test::TestInputs one_texel;
  one_texel.add("in", std::make_shared<Texture>(1, 1));
  for (const OpSpec* spec : sized_texture_ops()) {
    SCOPED_TRACE(spec->name);
    const bool has_texture_input =
        !spec->inputs.empty() && spec->inputs[0].type == ValueType::texture;
    for (const char* side : {"width", "height"}) {
      std::string msg;
      const nlohmann::json big = {{side, Limits{}.max_texture_side + 1}};
      // texture.bake checks its sides before it looks at its mesh inputs.
      EXPECT_EQ(has_texture_input ? op_error(spec->name, big, Limits{}, one_texel, &msg)
                                  : op_error(spec->name, big, Limits{}, &msg),
                side);
      EXPECT_NE(msg.find("8193"), std::string::npos) << msg;
      EXPECT_NE(msg.find("8192"), std::string::npos) << msg;
      EXPECT_NE(msg.find("--max-texture-side"), std::string::npos) << msg;
    }
  }
}

TEST(TextureSide, RaisedCapAllowsALongerSide) {
  Limits raised;
  raised.max_texture_side = 16384;
  EXPECT_EQ(op_error("texture.flat", {{"width", 16384}, {"height", 1}}, raised), "<no error>");
  EXPECT_EQ(op_error("texture.flat", {{"width", 16385}, {"height", 1}}, raised), "width");
  Limits lowered;
  lowered.max_texture_side = 64;
  EXPECT_EQ(op_error("texture.perlin", {{"width", 64}, {"height", 65}}, lowered), "height");
}

// What import_image says when it refuses `path` under `limits`; a failure
// of the test when it imports it.
std::string import_error(const fs::path& path, const Limits& limits) {
  try {
    import_image(path, limits);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  ADD_FAILURE() << "the image was imported";
  return {};
}

TEST(ImportLimits, PngBombHeaderIsRefusedBeforeAnyPixelIsAllocated) {
  ASSERT_TRUE(fs::exists(kPngBomb)) << kPngBomb;
  g_largest_allocation = 0;
  {
    const std::string msg = import_error(kPngBomb, Limits{});
    EXPECT_NE(msg.find(kPngBomb.string()), std::string::npos) << msg;
    EXPECT_NE(msg.find("100000x100000"), std::string::npos) << msg;
    EXPECT_NE(msg.find("--max-texture-side"), std::string::npos) << msg;
  }
  EXPECT_LT(g_largest_allocation.load(), kSmallAllocation);

  // The same through the op, blamed on its file parameter.
  std::string msg;
  g_largest_allocation = 0;
  EXPECT_EQ(op_error("texture.import", {{"file", kPngBomb.string()}}, Limits{}, &msg), "file");
  EXPECT_LT(g_largest_allocation.load(), kSmallAllocation);
  EXPECT_NE(msg.find("100000x100000"), std::string::npos) << msg;
  // Even the ceiling does not let it through.
  Limits most;
  most.max_texture_side = kTextureSideCeiling;
  EXPECT_EQ(op_error("texture.import", {{"file", kPngBomb.string()}}, most, &msg), "file");
  EXPECT_LT(g_largest_allocation.load(), kSmallAllocation);
}

TEST(ImportLimits, FileOverTheByteCapIsRefusedBeforeItIsRead) {
  Limits tiny;
  tiny.max_import_bytes = 68;  // the bomb is 69 bytes
  const std::string msg = import_error(kPngBomb, tiny);
  EXPECT_NE(msg.find(kPngBomb.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("69 bytes"), std::string::npos) << msg;
  EXPECT_NE(msg.find("--max-import-bytes"), std::string::npos) << msg;
  // Refused on its size, so the header was never looked at.
  EXPECT_EQ(msg.find("x100000"), std::string::npos) << msg;
}

TEST(ImportLimits, FontOverTheByteCapIsAnErrorOnTheFont) {
  test::TempDir dir;
  const fs::path font = dir.write("big.ttf", std::string(4096, 'x'));
  Limits tiny;
  tiny.max_import_bytes = 4095;
  std::string msg;
  EXPECT_EQ(op_error("texture.text", {{"font", font.string()}}, tiny, &msg), "font");
  EXPECT_NE(msg.find(font.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("--max-import-bytes"), std::string::npos) << msg;
  // Within the cap, the same file fails as what it is: not a font.
  tiny.max_import_bytes = 4096;
  EXPECT_EQ(op_error("texture.text", {{"font", font.string()}}, tiny, &msg), "font");
  EXPECT_EQ(msg.find("--max-import-bytes"), std::string::npos) << msg;
}

}  // namespace
}  // namespace kiln
