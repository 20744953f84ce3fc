#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include <gtest/gtest.h>

#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "baker/texture/resize.h"
#include "baker/texture/sample.h"
#include "baker/texture/warp.h"
#include "support/op_harness.h"
#include "support/texture_fixtures.h"
#include "support/threads.h"

namespace {

using kiln::test::max_abs_difference;

using kiln::test::flat_texture;

using kiln::Edges;
using kiln::SampleFilter;
using kiln::Texture;

constexpr Edges kEdges[] = {Edges::wrap, Edges::clamp};
constexpr SampleFilter kFilters[] = {SampleFilter::nearest, SampleFilter::bilinear};

using kiln::test::random_texture;

bool same_pixel(const Texture& a, int ax, int ay, const Texture& b, int bx, int by) {
  return std::equal(a.pixel(ax, ay), a.pixel(ax, ay) + 4, b.pixel(bx, by));
}

Texture texture_of(const kiln::Value& v) {
  return *std::get<std::shared_ptr<Texture>>(v);
}

// --- sampling ---------------------------------------------------------------

TEST(Sample, PixelCentresReturnStoredValues) {
  const Texture t = random_texture(7, 5, 1);
  for (SampleFilter f : kFilters)
    for (Edges e : kEdges)
      for (int y = 0; y < t.height; ++y)
        for (int x = 0; x < t.width; ++x) {
          Texture px(1, 1);
          kiln::store_sample(px.pixel(0, 0), kiln::sample_texture(t, x + 0.5, y + 0.5, f, e));
          EXPECT_TRUE(same_pixel(px, 0, 0, t, x, y)) << x << " " << y;
        }
}

TEST(Sample, EdgesWrapOrClamp) {
  const Texture t = random_texture(6, 4, 2);
  Texture px(1, 1);
  kiln::store_sample(px.pixel(0, 0),
                     kiln::sample_texture(t, -0.5, 4.5, SampleFilter::nearest, Edges::wrap));
  EXPECT_TRUE(same_pixel(px, 0, 0, t, 5, 0));
  kiln::store_sample(px.pixel(0, 0),
                     kiln::sample_texture(t, -0.5, 4.5, SampleFilter::bilinear, Edges::clamp));
  EXPECT_TRUE(same_pixel(px, 0, 0, t, 0, 3));
  // Halfway between the last column and (wrapped) the first.
  const glm::vec4 mid = kiln::sample_texture(t, 6.0, 0.5, SampleFilter::bilinear, Edges::wrap);
  EXPECT_NEAR(mid.r * 65535.0f, 0.5f * (t.pixel(5, 0)[0] + t.pixel(0, 0)[0]), 0.05f);
  EXPECT_EQ(kiln::edge_index(-1, 6, Edges::wrap), 5);
  EXPECT_EQ(kiln::edge_index(13, 6, Edges::wrap), 1);
  EXPECT_EQ(kiln::edge_index(-3, 6, Edges::clamp), 0);
  EXPECT_EQ(kiln::edge_index(9, 6, Edges::clamp), 5);
}

// --- transform --------------------------------------------------------------

Texture transformed(const Texture& t, kiln::TransformParams p) {
  return kiln::transform_texture(t, p);
}

TEST(Transform, IdentityReturnsTheInputExactly) {
  const Texture t = random_texture(23, 17, 3);
  for (SampleFilter f : kFilters)
    for (Edges e : kEdges) {
      kiln::TransformParams p;
      p.filter = f;
      p.edges = e;
      EXPECT_EQ(transformed(t, p).rgba, t.rgba);
      p.centre = {0.2f, 0.9f};  // the centre of a no-op does not matter
      EXPECT_EQ(transformed(t, p).rgba, t.rgba);
    }
}

TEST(Transform, FourQuarterTurnsAreIdentity) {
  const Texture t = random_texture(16, 16, 4);
  for (SampleFilter f : kFilters) {
    kiln::TransformParams p;
    p.rotate = 90.0f;
    p.filter = f;
    Texture r = t;
    for (int i = 0; i < 4; ++i) r = transformed(r, p);
    EXPECT_EQ(r.rgba, t.rgba);
    // One quarter turn is a permutation of the pixels, not the identity.
    const Texture once = transformed(t, p);
    EXPECT_NE(once.rgba, t.rgba);
    std::vector<uint16_t> a = once.rgba, b = t.rgba;
    std::sort(a.begin(), a.end());
    std::sort(b.begin(), b.end());
    EXPECT_EQ(a, b);
  }
}

TEST(Transform, QuarterTurnIsClockwise) {
  Texture t(8, 8);
  t.pixel(7, 0)[0] = 1000;  // top right goes to bottom right
  kiln::TransformParams p;
  p.rotate = 90.0f;
  p.filter = SampleFilter::nearest;
  EXPECT_EQ(transformed(t, p).pixel(7, 7)[0], 1000);
}

TEST(Transform, WholePixelOffsetIsACyclicShift) {
  const Texture t = random_texture(20, 12, 5);
  const int dx = 3, dy = -5;
  for (SampleFilter f : kFilters) {
    kiln::TransformParams p;
    p.offset = {float(dx) / 20.0f, float(dy) / 12.0f};
    p.filter = f;
    const Texture s = transformed(t, p);
    for (int y = 0; y < 12; ++y)
      for (int x = 0; x < 20; ++x)
        ASSERT_TRUE(same_pixel(s, (x + dx + 20) % 20, (y + dy + 12) % 12, t, x, y)) << x << y;
  }
}

TEST(Transform, NewSizeResamplesTheSameArea) {
  // A 2x nearest enlargement repeats every pixel in a 2x2 block.
  const Texture t = random_texture(5, 3, 6);
  kiln::TransformParams p;
  p.width = 10;
  p.height = 6;
  p.filter = SampleFilter::nearest;
  const Texture big = transformed(t, p);
  ASSERT_EQ(big.width, 10);
  ASSERT_EQ(big.height, 6);
  for (int y = 0; y < 6; ++y)
    for (int x = 0; x < 10; ++x) EXPECT_TRUE(same_pixel(big, x, y, t, x / 2, y / 2));
}

TEST(Transform, IndependentOfThreadCount) {
  const Texture t = random_texture(131, 97, 7);
  kiln::TransformParams p;
  p.rotate = 33.0f;
  p.scale = {1.3f, 0.7f};
  p.offset = {0.1f, -0.2f};
  Texture one, two;
  kiln::test::on_threads(1, [&] { one = transformed(t, p); });
  kiln::test::on_threads(kiln::test::kManyThreads, [&] { two = transformed(t, p); });
  EXPECT_EQ(one.rgba, two.rgba);
}

TEST(TransformOp, RunsThroughTheRegistry) {
  const Texture t = random_texture(16, 16, 8);
  kiln::test::TestInputs inputs;
  inputs.add("in", std::make_shared<Texture>(t));
  const Texture out = texture_of(kiln::test::run_op(
      "texture.transform", {{"rotate", 180.0}, {"filter", "nearest"}, {"width", 32}}, inputs));
  ASSERT_EQ(out.width, 32);
  ASSERT_EQ(out.height, 16);
  // A half turn about the centre: pixel (x, y) comes from (15 - x, 15 - y).
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 32; ++x) EXPECT_TRUE(same_pixel(out, x, y, t, 15 - x / 2, 15 - y));
}

TEST(TransformOp, UnknownEnumValueIsAnOpError) {
  // Validation rejects it in projects; the run function still names the parameter.
  const kiln::OpSpec* spec = kiln::Registry::global().find("texture.transform");
  ASSERT_NE(spec, nullptr);
  nlohmann::json params = kiln::test::default_params(*spec);
  params["edges"] = "mirror";
  kiln::test::TestInputs inputs;
  inputs.add("in", std::make_shared<Texture>(random_texture(4, 4, 9)));
  const kiln::ReadScope scope(".");
  const kiln::Limits limits;
  kiln::OpContext ctx(params, inputs, ".", "t", scope, limits);
  try {
    spec->run(ctx);
    ADD_FAILURE() << "no error";
  } catch (const kiln::OpError& e) {
    EXPECT_EQ(e.param(), "edges");
  }
  EXPECT_THROW(kiln::test::run_op("texture.transform", {{"filter", "cubic"}}, inputs),
               std::invalid_argument);
}

// --- distort ----------------------------------------------------------------

TEST(Distort, FlatHalfMapIsIdentity) {
  const Texture t = random_texture(19, 13, 10);
  const uint16_t half = kiln::to_unorm16(0.5f);
  for (int map_side : {19, 4})
    for (SampleFilter f : kFilters)
      for (Edges e : kEdges) {
        const Texture map = flat_texture(map_side, map_side == 19 ? 13 : 7, half, half, 0, 65535);
        EXPECT_EQ(kiln::distort_texture(t, map, {37.0f, e, f}).rgba, t.rgba) << map_side;
      }
}

TEST(Distort, ConstantMapIsAShiftByAmount) {
  // Red 0 is the largest negative x displacement: every pixel reads `amount`
  // pixels to its left, so the content moves right.
  const Texture t = random_texture(15, 9, 11);
  const Texture map = flat_texture(3, 3, 0, 32768, 0, 65535);
  const Texture s = kiln::distort_texture(t, map, {4.0f, Edges::wrap, SampleFilter::bilinear});
  for (int y = 0; y < 9; ++y)
    for (int x = 0; x < 15; ++x) ASSERT_TRUE(same_pixel(s, (x + 4) % 15, y, t, x, y));
}

TEST(Distort, IndependentOfThreadCount) {
  const Texture t = random_texture(101, 67, 12);
  const Texture map = random_texture(40, 30, 13);
  const kiln::DistortParams p{6.5f, Edges::clamp, SampleFilter::bilinear};
  Texture one, two;
  kiln::test::on_threads(1, [&] { one = kiln::distort_texture(t, map, p); });
  kiln::test::on_threads(kiln::test::kManyThreads, [&] { two = kiln::distort_texture(t, map, p); });
  EXPECT_EQ(one.rgba, two.rgba);
}

TEST(DistortOp, RunsThroughTheRegistry) {
  const Texture t = random_texture(12, 10, 14);
  kiln::test::TestInputs inputs;
  inputs.add("in", std::make_shared<Texture>(t));
  inputs.add("map", std::make_shared<Texture>(flat_texture(5, 5, 32768, 65535, 0, 65535)));
  const Texture out = texture_of(
      kiln::test::run_op("texture.distort", {{"amount", 0.0}, {"edges", "clamp"}}, inputs));
  EXPECT_EQ(out.rgba, t.rgba);
}

// --- twirl and bulge --------------------------------------------------------

// Pixel centres at least `radius` (in pixels) from `centre` (in pixels).
template <class Fn>
void for_outside(const Texture& t, double cx, double cy, double radius, const Fn& fn) {
  for (int y = 0; y < t.height; ++y)
    for (int x = 0; x < t.width; ++x)
      if (std::hypot(x + 0.5 - cx, y + 0.5 - cy) >= radius) fn(x, y);
}

TEST(Twirl, PixelsOutsideTheRadiusAreUnchanged) {
  const Texture t = random_texture(40, 30, 15);
  kiln::TwirlParams p;
  p.angle = 200.0f;
  p.radius = 0.3f;  // 9 pixels
  p.centre = {0.25f, 0.5f};
  const Texture w = kiln::twirl_texture(t, p);
  EXPECT_NE(w.rgba, t.rgba);
  int outside = 0;
  for_outside(t, 10.0, 15.0, 9.0, [&](int x, int y) {
    ++outside;
    EXPECT_TRUE(same_pixel(w, x, y, t, x, y)) << x << " " << y;
  });
  EXPECT_GT(outside, 900);
}

TEST(Twirl, ZeroAngleIsIdentityAndThreadCountDoesNotMatter) {
  const Texture t = random_texture(33, 21, 16);
  kiln::TwirlParams p;
  p.angle = 0.0f;
  EXPECT_EQ(kiln::twirl_texture(t, p).rgba, t.rgba);
  p.angle = 123.0f;
  Texture one, two;
  kiln::test::on_threads(1, [&] { one = kiln::twirl_texture(t, p); });
  kiln::test::on_threads(kiln::test::kManyThreads, [&] { two = kiln::twirl_texture(t, p); });
  EXPECT_EQ(one.rgba, two.rgba);
}

TEST(Bulge, PixelsOutsideTheRadiusAreUnchanged) {
  const Texture t = random_texture(30, 40, 17);
  for (float amount : {-1.0f, -0.4f, 0.7f, 1.0f}) {
    kiln::BulgeParams p;
    p.amount = amount;
    p.radius = 0.4f;  // 12 pixels
    p.centre = {0.5f, 0.75f};
    const Texture w = kiln::bulge_texture(t, p);
    EXPECT_NE(w.rgba, t.rgba) << amount;
    for_outside(t, 15.0, 30.0, 12.0,
                [&](int x, int y) { EXPECT_TRUE(same_pixel(w, x, y, t, x, y)) << x << " " << y; });
  }
}

TEST(Bulge, MagnifiesTheMiddle) {
  // Concentric rings: a positive bulge pushes the first ring outwards.
  Texture t(64, 64);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x)
      t.pixel(x, y)[0] = std::hypot(x + 0.5 - 32.0, y + 0.5 - 32.0) < 6.0 ? 60000 : 0;
  kiln::BulgeParams p;
  p.amount = 0.8f;
  p.filter = SampleFilter::nearest;
  const Texture w = kiln::bulge_texture(t, p);
  EXPECT_EQ(t.pixel(32 + 8, 32)[0], 0);
  EXPECT_EQ(w.pixel(32 + 8, 32)[0], 60000);
  p.amount = 0.0f;
  EXPECT_EQ(kiln::bulge_texture(t, p).rgba, t.rgba);
}

TEST(WarpOps, TwirlAndBulgeRunThroughTheRegistry) {
  const Texture t = random_texture(24, 24, 18);
  for (const char* op : {"texture.twirl", "texture.bulge"}) {
    kiln::test::TestInputs inputs;
    inputs.add("in", std::make_shared<Texture>(t));
    const Texture out = texture_of(kiln::test::run_op(op, {{"radius", 0.25}}, inputs));
    ASSERT_EQ(out.width, 24);
    EXPECT_NE(out.rgba, t.rgba) << op;
    for_outside(t, 12.0, 12.0, 6.0,
                [&](int x, int y) { EXPECT_TRUE(same_pixel(out, x, y, t, x, y)) << op; });
  }
}

// --- paste ------------------------------------------------------------------

TEST(Paste, TransparentImageLeavesTheBackground) {
  const Texture bg = random_texture(32, 24, 19);
  Texture image = random_texture(20, 10, 20);
  for (size_t i = 3; i < image.rgba.size(); i += 4) image.rgba[i] = 0;
  for (bool wrap : {false, true}) {
    Texture out = bg;
    kiln::PasteParams p;
    p.position = {0.1f, 0.9f};
    p.scale = {2.3f, 1.7f};
    p.rotate = 30.0f;
    p.wrap = wrap;
    kiln::paste_texture(out, image, p);
    EXPECT_EQ(out.rgba, bg.rgba);
  }
}

TEST(Paste, OpaqueImageAtPixelPositionIsCopied) {
  const Texture bg = random_texture(16, 16, 21);
  Texture image = random_texture(4, 6, 22);
  for (size_t i = 3; i < image.rgba.size(); i += 4) image.rgba[i] = 65535;
  for (SampleFilter f : kFilters) {
    Texture out = bg;
    kiln::PasteParams p;
    p.filter = f;
    kiln::paste_texture(out, image, p);
    for (int y = 0; y < 16; ++y)
      for (int x = 0; x < 16; ++x) {
        const bool inside = x >= 6 && x < 10 && y >= 5 && y < 11;
        if (inside)
          EXPECT_TRUE(same_pixel(out, x, y, image, x - 6, y - 5)) << x << " " << y;
        else
          EXPECT_TRUE(same_pixel(out, x, y, bg, x, y)) << x << " " << y;
      }
  }
}

TEST(Paste, WrapContinuesAcrossTheEdges) {
  const Texture bg = flat_texture(10, 10, 0, 0, 0, 65535);
  const Texture image = flat_texture(4, 4, 65535, 0, 0, 65535);
  kiln::PasteParams p;
  p.position = {0.0f, 0.0f};
  p.filter = SampleFilter::nearest;
  Texture clipped = bg, wrapped = bg;
  kiln::paste_texture(clipped, image, p);
  p.wrap = true;
  kiln::paste_texture(wrapped, image, p);
  EXPECT_EQ(clipped.pixel(9, 9)[0], 0);
  EXPECT_EQ(wrapped.pixel(9, 9)[0], 65535);
  EXPECT_EQ(clipped.pixel(0, 0)[0], 65535);
  int red = 0;
  for (size_t i = 0; i < wrapped.rgba.size(); i += 4) red += wrapped.rgba[i] == 65535;
  EXPECT_EQ(red, 16);
}

TEST(Paste, HalfAlphaBlends) {
  Texture bg = flat_texture(4, 4, 0, 65535, 0, 0);
  const Texture image = flat_texture(4, 4, 65535, 0, 0, 32768);
  kiln::paste_texture(bg, image, {});
  const uint16_t* px = bg.pixel(1, 2);
  EXPECT_NEAR(px[0], 32768, 1);
  EXPECT_NEAR(px[1], 32767, 1);
  EXPECT_EQ(px[2], 0);
  EXPECT_EQ(px[3], 32768);
}

TEST(PasteOp, PastesInPlaceThroughTheRegistry) {
  const Texture bg = random_texture(16, 16, 23);
  auto input = std::make_shared<Texture>(bg);
  const Texture* address = input.get();
  kiln::test::TestInputs inputs;
  inputs.add("background", input);
  input.reset();
  inputs.add("image", std::make_shared<Texture>(flat_texture(2, 2, 1, 2, 3, 65535)));
  auto out = std::get<std::shared_ptr<Texture>>(
      kiln::test::run_op("texture.paste", {{"position", {0.25, 0.75}}, {"scale", 2.0}}, inputs));
  EXPECT_EQ(out.get(), address);
  for (int y = 0; y < 16; ++y)
    for (int x = 0; x < 16; ++x) {
      const bool inside = x >= 2 && x < 6 && y >= 10 && y < 14;
      EXPECT_EQ(out->pixel(x, y)[0], inside ? 1 : bg.pixel(x, y)[0]) << x << " " << y;
    }
}

// --- resize -----------------------------------------------------------------

TEST(Resize, SameSizeBoxIsIdentity) {
  const Texture t = random_texture(21, 14, 24);
  EXPECT_LE(max_abs_difference(kiln::resize_texture(t, 21, 14, "box"), t), 1);
}

TEST(Resize, ConstantStaysConstantAndSizeIsRight) {
  const Texture t = flat_texture(17, 9, 0, 12345, 40000, 65535);
  for (const char* f : kiln::kResizeFilters)
    for (auto [w, h] : {std::pair{34, 18}, std::pair{5, 3}, std::pair{1, 1}, std::pair{17, 40}}) {
      const Texture r = kiln::resize_texture(t, w, h, f);
      ASSERT_EQ(r.width, w);
      ASSERT_EQ(r.height, h);
      ASSERT_EQ(r.rgba.size(), size_t(w) * h * 4);
      EXPECT_LE(max_abs_difference(r, flat_texture(w, h, 0, 12345, 40000, 65535)), 1)
          << f << " " << w << "x" << h;
    }
}

TEST(Resize, HalvingWithABoxAveragesPairs) {
  Texture t(4, 1);
  const uint16_t v[4] = {0, 20000, 40000, 60000};
  for (int x = 0; x < 4; ++x) t.pixel(x, 0)[0] = v[x];
  const Texture r = kiln::resize_texture(t, 2, 1, "box");
  EXPECT_NEAR(r.pixel(0, 0)[0], 10000, 1);
  EXPECT_NEAR(r.pixel(1, 0)[0], 50000, 1);
}

TEST(ResizeOp, RunsThroughTheRegistry) {
  const Texture t = flat_texture(8, 8, 100, 200, 300, 400);
  kiln::test::TestInputs inputs;
  inputs.add("in", std::make_shared<Texture>(t));
  const Texture out = texture_of(kiln::test::run_op(
      "texture.resize", {{"width", 24}, {"height", 3}, {"filter", "gaussian"}}, inputs));
  ASSERT_EQ(out.width, 24);
  ASSERT_EQ(out.height, 3);
  EXPECT_LE(max_abs_difference(out, flat_texture(24, 3, 100, 200, 300, 400)), 1);
  EXPECT_THROW(kiln::test::run_op("texture.resize", {{"filter", "mitchell"}}, inputs),
               std::invalid_argument);
}

// --- specs ------------------------------------------------------------------

TEST(WarpOps, SpecsHaveDefaultsRangesAndDocs) {
  for (const char* name : {"texture.transform", "texture.distort", "texture.twirl", "texture.bulge",
                           "texture.paste", "texture.resize"}) {
    const kiln::OpSpec* spec = kiln::Registry::global().find(name);
    ASSERT_NE(spec, nullptr) << name;
    EXPECT_EQ(spec->version, 1) << name;
    EXPECT_FALSE(spec->doc.empty()) << name;
    EXPECT_EQ(spec->output, kiln::ValueType::texture);
    for (const kiln::ParamSpec& p : spec->params) {
      EXPECT_FALSE(p.default_value.is_null()) << name << " " << p.name;
      EXPECT_FALSE(p.doc.empty()) << name << " " << p.name;
      EXPECT_TRUE((p.min && p.max) || !p.values.empty() || p.type == kiln::ParamType::Bool)
          << name << " " << p.name;
    }
  }
  const kiln::OpSpec* paste = kiln::Registry::global().find("texture.paste");
  ASSERT_EQ(paste->inputs.size(), 2u);
  EXPECT_EQ(paste->inputs[0].name, "background");
  EXPECT_EQ(paste->inputs[1].name, "image");
  const kiln::OpSpec* distort = kiln::Registry::global().find("texture.distort");
  ASSERT_EQ(distort->inputs.size(), 2u);
  EXPECT_EQ(distort->inputs[1].name, "map");
}

}  // namespace
