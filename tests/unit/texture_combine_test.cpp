#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <random>
#include <string>
#include <variant>
#include <vector>

#include <gtest/gtest.h>

#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "baker/texture/combine.h"
#include "support/op_harness.h"
#include "support/texture_fixtures.h"
#include "support/threads.h"

namespace {

using kiln::test::max_abs_difference;

using kiln::test::flat_texture;

using kiln::MaskMode;
using kiln::MergeMode;
using kiln::Texture;

using kiln::test::random_texture;

Texture merged(Texture base, const Texture& top, MergeMode mode) {
  kiln::merge_into(base, top, mode);
  return base;
}

Texture masked(Texture a, const Texture& b, const Texture& m, MaskMode mode) {
  kiln::mask_into(a, b, m, mode);
  return a;
}

Texture run_merge(const std::string& mode, const std::vector<Texture>& ins) {
  kiln::test::TestInputs inputs;
  for (const Texture& t : ins) inputs.add("in", std::make_shared<Texture>(t));
  return *std::get<std::shared_ptr<Texture>>(
      kiln::test::run_op("texture.merge", {{"mode", mode}}, inputs));
}

const std::vector<MergeMode> kAllModes = {
    MergeMode::add,   MergeMode::sub,        MergeMode::mul,       MergeMode::difference,
    MergeMode::alpha, MergeMode::brightness, MergeMode::hardlight, MergeMode::screen,
    MergeMode::min,   MergeMode::max,        MergeMode::addsmooth};

TEST(Merge, NeutralTopsAreIdentity) {
  const Texture t = random_texture(37, 23, 1);
  const Texture black = flat_texture(37, 23, 0, 0, 0, 0);
  const Texture white = flat_texture(37, 23, 65535, 65535, 65535, 65535);
  EXPECT_EQ(merged(t, black, MergeMode::add).rgba, t.rgba);
  EXPECT_EQ(merged(t, black, MergeMode::sub).rgba, t.rgba);
  EXPECT_EQ(merged(t, black, MergeMode::difference).rgba, t.rgba);
  EXPECT_EQ(merged(t, black, MergeMode::screen).rgba, t.rgba);
  EXPECT_EQ(merged(t, black, MergeMode::addsmooth).rgba, t.rgba);
  EXPECT_EQ(merged(t, black, MergeMode::max).rgba, t.rgba);
  EXPECT_EQ(merged(t, white, MergeMode::mul).rgba, t.rgba);
  EXPECT_EQ(merged(t, white, MergeMode::min).rgba, t.rgba);
  // A fully transparent top leaves colour and alpha alone.
  EXPECT_LE(max_abs_difference(merged(t, black, MergeMode::alpha), t), 1);
  const Texture mid = flat_texture(37, 23, 32768, 32768, 32768, 32768);
  EXPECT_LE(max_abs_difference(merged(t, mid, MergeMode::brightness), t), 1);
}

TEST(Merge, MinAndMaxCommute) {
  const Texture a = random_texture(29, 31, 2), b = random_texture(29, 31, 3);
  for (MergeMode m : {MergeMode::min, MergeMode::max, MergeMode::add, MergeMode::mul,
                      MergeMode::screen, MergeMode::difference})
    EXPECT_EQ(merged(a, b, m).rgba, merged(b, a, m).rgba) << int(m);
}

TEST(Merge, OpaqueTopOverAnythingIsTheTop) {
  Texture top = random_texture(19, 13, 4);
  for (size_t i = 3; i < top.rgba.size(); i += 4) top.rgba[i] = 65535;
  const Texture base = random_texture(19, 13, 5);
  EXPECT_EQ(merged(base, top, MergeMode::alpha).rgba, top.rgba);
  // Over an opaque base the result stays opaque.
  Texture opaque = base;
  for (size_t i = 3; i < opaque.rgba.size(); i += 4) opaque.rgba[i] = 65535;
  const Texture o = merged(opaque, random_texture(19, 13, 6), MergeMode::alpha);
  for (size_t i = 3; i < o.rgba.size(); i += 4) EXPECT_EQ(o.rgba[i], 65535);
}

TEST(Merge, HardlightEndpoints) {
  // Black top gives black, white gives white, mid grey gives the base.
  const Texture t = random_texture(16, 16, 7);
  EXPECT_EQ(merged(t, flat_texture(16, 16, 0, 0, 0, 0), MergeMode::hardlight).rgba,
            flat_texture(16, 16, 0, 0, 0, 0).rgba);
  EXPECT_EQ(merged(t, flat_texture(16, 16, 65535, 65535, 65535, 65535), MergeMode::hardlight).rgba,
            flat_texture(16, 16, 65535, 65535, 65535, 65535).rgba);
  EXPECT_LE(
      max_abs_difference(
          merged(t, flat_texture(16, 16, 32768, 32768, 32768, 32768), MergeMode::hardlight), t),
      1);
}

TEST(Merge, FoldsLeftToRightThroughTheRegistry) {
  const Texture a = random_texture(24, 16, 8), b = random_texture(24, 16, 9),
                c = random_texture(24, 16, 10);
  EXPECT_EQ(run_merge("sub", {a, b, c}).rgba,
            merged(merged(a, b, MergeMode::sub), c, MergeMode::sub).rgba);
  // Later inputs go over earlier ones.
  Texture top = c;
  for (size_t i = 3; i < top.rgba.size(); i += 4) top.rgba[i] = 65535;
  EXPECT_EQ(run_merge("alpha", {a, b, top}).rgba, top.rgba);
  EXPECT_NE(run_merge("alpha", {top, a, b}).rgba, top.rgba);
  // One input is returned unchanged, in place.
  auto input = std::make_shared<Texture>(a);
  const Texture* address = input.get();
  kiln::test::TestInputs inputs;
  inputs.add("in", input);
  input.reset();
  auto out = std::get<std::shared_ptr<Texture>>(
      kiln::test::run_op("texture.merge", {{"mode", "mul"}}, inputs));
  EXPECT_EQ(out.get(), address);
  EXPECT_EQ(out->rgba, a.rgba);
}

TEST(Merge, SizeMismatchNamesTheInput) {
  const Texture a = random_texture(8, 8, 11), b = random_texture(8, 4, 12);
  try {
    run_merge("add", {a, a, b});
    FAIL() << "expected OpError";
  } catch (const kiln::OpError& e) {
    EXPECT_NE(std::string(e.what()).find("input 2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("8x4"), std::string::npos) << e.what();
  }
}

TEST(Merge, IndependentOfThreadCount) {
  const Texture a = random_texture(131, 67, 13), b = random_texture(131, 67, 14);
  for (MergeMode m : kAllModes) {
    Texture one, two;
    kiln::test::on_threads(1, [&] { one = merged(a, b, m); });
    kiln::test::on_threads(kiln::test::kManyThreads, [&] { two = merged(a, b, m); });
    EXPECT_EQ(one.rgba, two.rgba) << int(m);
  }
}

Texture run_mask(const std::string& mode, const Texture& a, const Texture& b, const Texture& m) {
  kiln::test::TestInputs inputs;
  inputs.add("a", std::make_shared<Texture>(a));
  inputs.add("b", std::make_shared<Texture>(b));
  inputs.add("mask", std::make_shared<Texture>(m));
  return *std::get<std::shared_ptr<Texture>>(
      kiln::test::run_op("texture.mask", {{"mode", mode}}, inputs));
}

TEST(Mask, BlackMaskGivesAWhiteMaskGivesB) {
  const Texture a = random_texture(21, 17, 15), b = random_texture(21, 17, 16);
  // Only the red channel of the mask counts.
  const Texture black = flat_texture(21, 17, 0, 65535, 65535, 65535);
  const Texture white = flat_texture(21, 17, 65535, 0, 0, 0);
  EXPECT_EQ(run_mask("mix", a, b, black).rgba, a.rgba);
  EXPECT_EQ(run_mask("mix", a, b, white).rgba, b.rgba);
  for (const char* mode : {"add", "sub", "mul"})
    EXPECT_EQ(run_mask(mode, a, b, black).rgba, a.rgba) << mode;
  EXPECT_EQ(masked(a, b, white, MaskMode::add).rgba, merged(a, b, MergeMode::add).rgba);
  EXPECT_EQ(masked(a, b, white, MaskMode::sub).rgba, merged(a, b, MergeMode::sub).rgba);
  EXPECT_LE(max_abs_difference(masked(a, b, white, MaskMode::mul), merged(a, b, MergeMode::mul)),
            1);
}

TEST(Mask, HalfMaskIsTheAverage) {
  const Texture a = random_texture(9, 9, 17), b = random_texture(9, 9, 18);
  const Texture m = masked(a, b, flat_texture(9, 9, 32768, 0, 0, 0), MaskMode::mix);
  for (size_t i = 0; i < m.rgba.size(); ++i)
    EXPECT_NEAR(m.rgba[i], (double(a.rgba[i]) + b.rgba[i]) / 2.0, 1.0) << i;
}

TEST(Mask, SizeMismatchIsAnError) {
  const Texture a = random_texture(8, 8, 19);
  EXPECT_THROW(run_mask("mix", a, a, random_texture(4, 8, 20)), kiln::OpError);
  EXPECT_THROW(run_mask("mix", a, random_texture(8, 9, 21), a), kiln::OpError);
}

TEST(CombineOps, SpecsHaveDefaultsRangesAndDocs) {
  for (const char* name : {"texture.merge", "texture.mask"}) {
    const kiln::OpSpec* spec = kiln::Registry::global().find(name);
    ASSERT_NE(spec, nullptr) << name;
    EXPECT_EQ(spec->version, 1);
    EXPECT_FALSE(spec->doc.empty());
    for (const kiln::ParamSpec& p : spec->params) {
      EXPECT_FALSE(p.default_value.is_null()) << p.name;
      EXPECT_FALSE(p.doc.empty()) << p.name;
      EXPECT_TRUE((p.min && p.max) || !p.values.empty()) << p.name;
    }
  }
  const kiln::OpSpec* merge = kiln::Registry::global().find("texture.merge");
  ASSERT_EQ(merge->inputs.size(), 1u);
  EXPECT_TRUE(merge->inputs[0].variadic);
  EXPECT_EQ(kiln::Registry::global().find("texture.mask")->inputs.size(), 3u);
}

}  // namespace
