#include <cmath>
#include <cstdint>
#include <memory>
#include <random>
#include <variant>
#include <vector>

#include <gtest/gtest.h>

#include "baker/ops/op_context.h"
#include "baker/ops/registry.h"
#include "baker/texture/blur.h"
#include "support/op_harness.h"
#include "support/texture_fixtures.h"
#include "support/threads.h"

namespace {

using kiln::test::max_abs_difference;

using kiln::BlurParams;
using kiln::Edges;
using kiln::Texture;

using kiln::test::random_texture;

Texture blurred(Texture t, float rx, float ry, int passes, Edges edges) {
  kiln::blur_texture(t, BlurParams{rx, ry, passes, edges});
  return t;
}

std::vector<double> channel_means(const Texture& t) {
  std::vector<double> mean(4, 0.0);
  for (size_t i = 0; i < t.rgba.size(); ++i) mean[i % 4] += t.rgba[i];
  for (double& m : mean) m /= double(t.width) * t.height;
  return mean;
}

// Straightforward convolution with the same kernel (full taps plus fractional
// outer taps), rounding once per axis like the running-sum implementation.
void reference_axis(Texture& t, float radius, int passes, Edges edges, bool vertical) {
  if (radius <= 0.0f) return;
  const int n = int(std::floor(radius));
  const double frac = radius - n, weight = 2.0 * n + 1.0 + 2.0 * frac;
  const int len = vertical ? t.height : t.width, lines = vertical ? t.width : t.height;
  auto idx = [&](int i) {
    if (edges == Edges::clamp) return std::clamp(i, 0, len - 1);
    return ((i % len) + len) % len;
  };
  for (int line = 0; line < lines; ++line)
    for (int k = 0; k < 4; ++k) {
      auto px = [&](int i) -> uint16_t& {
        return vertical ? t.pixel(line, i)[k] : t.pixel(i, line)[k];
      };
      std::vector<double> v(len);
      for (int i = 0; i < len; ++i) v[i] = px(i);
      for (int p = 0; p < passes; ++p) {
        std::vector<double> out(len);
        for (int i = 0; i < len; ++i) {
          double s = frac * (v[idx(i - n - 1)] + v[idx(i + n + 1)]);
          for (int d = -n; d <= n; ++d) s += v[idx(i + d)];
          out[i] = s / weight;
        }
        v = out;
      }
      for (int i = 0; i < len; ++i) px(i) = uint16_t(std::clamp(v[i], 0.0, 65535.0) + 0.5);
    }
}

Texture reference_blur(Texture t, float rx, float ry, int passes, Edges edges) {
  reference_axis(t, rx, passes, edges, false);
  reference_axis(t, ry, passes, edges, true);
  return t;
}

TEST(Blur, ConstantImageStaysExactlyConstant) {
  Texture t(37, 23);
  for (size_t i = 0; i < t.rgba.size(); ++i) t.rgba[i] = uint16_t(12345 + 10000 * (i % 4));
  for (float r : {0.3f, 1.0f, 2.5f, 7.75f, 40.0f})
    for (int passes = 1; passes <= 5; ++passes)
      for (Edges e : {Edges::wrap, Edges::clamp})
        EXPECT_EQ(blurred(t, r, r * 0.5f, passes, e).rgba, t.rgba) << r << " " << passes;
}

TEST(Blur, ExtremeConstantsStayExact) {
  for (uint16_t c : {uint16_t(0), uint16_t(1), uint16_t(65534), uint16_t(65535)}) {
    Texture t(19, 11);
    std::fill(t.rgba.begin(), t.rgba.end(), c);
    EXPECT_EQ(blurred(t, 3.3f, 5.9f, 5, Edges::clamp).rgba, t.rgba) << c;
  }
}

TEST(Blur, KeepsTheMeanWithWrappedEdges) {
  const Texture t = random_texture(64, 48, 7);
  const std::vector<double> before = channel_means(t);
  for (float r : {0.5f, 2.0f, 3.7f, 20.0f}) {
    const std::vector<double> after = channel_means(blurred(t, r, r + 1.0f, 3, Edges::wrap));
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(after[k], before[k], 0.5) << r;
  }
}

TEST(Blur, RadiusZeroIsIdentity) {
  const Texture t = random_texture(33, 17, 3);
  EXPECT_EQ(blurred(t, 0.0f, 0.0f, 3, Edges::wrap).rgba, t.rgba);
  // One axis at zero leaves that axis alone: every column of a vertical-only
  // blur of a horizontal ramp stays as it was.
  Texture ramp(16, 9);
  for (int y = 0; y < 9; ++y)
    for (int x = 0; x < 16; ++x)
      for (int k = 0; k < 4; ++k) ramp.pixel(x, y)[k] = uint16_t(1000 * x);
  EXPECT_EQ(blurred(ramp, 0.0f, 4.0f, 3, Edges::clamp).rgba, ramp.rgba);
}

TEST(Blur, MatchesDirectConvolution) {
  const Texture t = random_texture(29, 21, 11);
  for (Edges e : {Edges::wrap, Edges::clamp})
    for (int passes : {1, 2, 3})
      for (float r : {0.25f, 1.0f, 2.6f, 9.0f}) {
        const Texture fast = blurred(t, r, r * 0.7f, passes, e);
        const Texture slow = reference_blur(t, r, r * 0.7f, passes, e);
        EXPECT_LE(max_abs_difference(fast, slow), 1) << r << " passes " << passes;
      }
}

TEST(Blur, RadiusLargerThanTheTexture) {
  const Texture t = random_texture(5, 3, 5);
  for (Edges e : {Edges::wrap, Edges::clamp}) {
    const Texture fast = blurred(t, 12.5f, 30.0f, 2, e);
    EXPECT_LE(max_abs_difference(fast, reference_blur(t, 12.5f, 30.0f, 2, e)), 1);
  }
}

TEST(Blur, FractionalRadiusWeighsTheOuterTaps) {
  Texture t(9, 1);
  t.pixel(4, 0)[0] = 40000;
  const Texture b = blurred(t, 1.5f, 0.0f, 1, Edges::clamp);
  // Box of 3 full taps and two half taps: weights 1/4 and 1/8.
  const uint16_t want[9] = {0, 0, 5000, 10000, 10000, 10000, 5000, 0, 0};
  for (int x = 0; x < 9; ++x) EXPECT_EQ(b.pixel(x, 0)[0], want[x]) << x;
}

TEST(Blur, WrapAndClampDifferOnlyNearEdges) {
  // Dark left half, bright right half: wrapping pulls bright into the left edge.
  Texture t(40, 8);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 40; ++x)
      for (int k = 0; k < 4; ++k) t.pixel(x, y)[k] = x < 20 ? 0 : 60000;
  const Texture w = blurred(t, 3.0f, 3.0f, 3, Edges::wrap);
  const Texture c = blurred(t, 3.0f, 3.0f, 3, Edges::clamp);
  EXPECT_GT(w.pixel(0, 4)[0], 10000);
  EXPECT_EQ(c.pixel(0, 4)[0], 0);
  EXPECT_LT(w.pixel(39, 4)[0], 50000);
  EXPECT_EQ(c.pixel(39, 4)[0], 60000);
  // Farther than the kernel's reach (3 passes x 3 px) from the wrap seam, the
  // edge rule does not matter.
  for (int x = 10; x < 30; ++x) EXPECT_EQ(w.pixel(x, 4)[0], c.pixel(x, 4)[0]) << x;
}

TEST(Blur, IndependentOfThreadCount) {
  const Texture t = random_texture(131, 97, 23);  // not multiples of the block sizes
  const Texture parallel = kiln::test::on_threads(
      kiln::test::kManyThreads, [&] { return blurred(t, 5.5f, 3.25f, 3, Edges::wrap); });
  const Texture serial =
      kiln::test::on_threads(1, [&] { return blurred(t, 5.5f, 3.25f, 3, Edges::wrap); });
  EXPECT_EQ(parallel.rgba, serial.rgba);
}

TEST(BlurOp, SpecHasDefaultsRangesAndDocs) {
  const kiln::OpSpec* spec = kiln::Registry::global().find("texture.blur");
  ASSERT_NE(spec, nullptr);
  EXPECT_EQ(spec->version, 2);
  ASSERT_EQ(spec->inputs.size(), 1u);
  EXPECT_EQ(spec->inputs[0].name, "in");
  EXPECT_EQ(spec->inputs[0].type, kiln::ValueType::texture);
  for (const kiln::ParamSpec& p : spec->params) {
    EXPECT_FALSE(p.default_value.is_null()) << p.name;
    EXPECT_FALSE(p.doc.empty()) << p.name;
    EXPECT_TRUE((p.min && p.max) || !p.values.empty()) << p.name;
  }
}

TEST(BlurOp, BlursInPlaceThroughTheRegistry) {
  const kiln::OpSpec* spec = kiln::Registry::global().find("texture.blur");
  ASSERT_NE(spec, nullptr);
  const Texture original = random_texture(24, 16, 9);
  auto input = std::make_shared<Texture>(original);
  const Texture* address = input.get();
  kiln::test::TestInputs inputs;
  inputs.add("in", input, {1, 2});
  input.reset();
  auto out = std::get<std::shared_ptr<Texture>>(kiln::test::run_op(
      "texture.blur", {{"radius", {1.5, 2.0}}, {"edges", "clamp"}}, inputs, "blur"));
  EXPECT_EQ(out.get(), address);
  EXPECT_EQ(out->rgba, blurred(original, 1.5f, 2.0f, 3, Edges::clamp).rgba);
}

}  // namespace
