// Vertex layouts of the static and dynamic programs and the error bounds of
// their quantised storage: unorm16 positions, oct16 and snorm8 normals,
// snorm8 tangents, half UVs, unorm8 colours.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <iostream>
#include <random>
#include <vector>

#include "packer/vertex_layout.h"

namespace kiln {
namespace {

double angle_degrees(glm::vec3 a, glm::vec3 b) {
  const glm::dvec3 x = glm::normalize(glm::dvec3(a)), y = glm::normalize(glm::dvec3(b));
  return glm::degrees(std::atan2(glm::length(glm::cross(x, y)), glm::dot(x, y)));
}

// Unit vectors: random, the axes and the octahedron's fold lines.
std::vector<glm::vec3> unit_vectors() {
  std::vector<glm::vec3> out;
  std::mt19937 rng(1);
  std::normal_distribution<float> g;
  for (int i = 0; i < 200000; ++i) {
    glm::vec3 v(g(rng), g(rng), g(rng));
    if (glm::length(v) > 1e-3f) out.push_back(glm::normalize(v));
  }
  for (int i = 0; i < 3; ++i)
    for (float s : {-1.0f, 1.0f}) {
      glm::vec3 v(0.0f);
      v[i] = s;
      out.push_back(v);
    }
  for (int i = 0; i <= 1000; ++i) {
    const float t = float(i) / 1000.0f;
    out.push_back(glm::normalize(glm::vec3(t, 1.0f - t, -1e-4f)));
    out.push_back(glm::normalize(glm::vec3(-t, t - 1.0f, 0.0f)));
  }
  return out;
}

TEST(VertexLayout, AttributesInTheGivenOrderEachAlignedTo4Bytes) {
  ProgramOptions o;
  use_float32_storage(o);
  VertexLayout f = make_vertex_layout({"position", "normal", "uv0"}, o);
  ASSERT_EQ(f.attributes.size(), 3u);
  EXPECT_EQ(f.find("normal")->offset, 12u);
  EXPECT_EQ(f.find("uv0")->offset, 24u);
  EXPECT_EQ(f.stride, 32u);

  o.position = PositionStorage::unorm16;
  o.normal = NormalStorage::oct16;
  o.uv = UvStorage::float16;
  o.color = ColorStorage::unorm8;
  VertexLayout q = make_vertex_layout({"position", "uv0", "color0", "normal", "tangent", "uv1"}, o);
  const uint32_t want_offset[6] = {0, 8, 12, 16, 20, 24};
  const VertexFormat want_format[6] = {VertexFormat::Unorm16x4, VertexFormat::Float16x2,
                                       VertexFormat::Unorm8x4,  VertexFormat::Snorm16x2,
                                       VertexFormat::Snorm8x4,  VertexFormat::Float16x2};
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(q.attributes[i].offset, want_offset[i]) << i;
    EXPECT_EQ(q.attributes[i].format, want_format[i]) << i;
  }
  EXPECT_EQ(q.stride, 28u);
  o.normal = NormalStorage::snorm8;
  EXPECT_EQ(make_vertex_layout({"position", "normal"}, o).attributes[1].format,
            VertexFormat::Snorm8x4);
  o.normal = NormalStorage::float32;
  EXPECT_EQ(make_vertex_layout({"tangent"}, o).attributes[0].format, VertexFormat::Float32x4);
  EXPECT_EQ(ProgramOptions{}.position, PositionStorage::unorm16);  // compact by default
  EXPECT_EQ(ProgramOptions{}.normal, NormalStorage::oct16);
  EXPECT_EQ(ProgramOptions{}.uv, UvStorage::float16);
  EXPECT_EQ(ProgramOptions{}.color, ColorStorage::unorm8);
  EXPECT_THROW(make_vertex_layout({"position", "wobble"}, o), std::runtime_error);
  EXPECT_THROW(make_vertex_layout({"position", "position"}, o), std::runtime_error);
}

TEST(VertexLayout, Unorm16PositionsAreWithinHalfAStepOfTheExtent) {
  ProgramOptions o;
  o.position = PositionStorage::unorm16;
  const VertexLayout l = make_vertex_layout({"position"}, o);
  const glm::vec3 lo(-3.0f, 10.0f, 5.0f), hi(7.0f, 10.5f, 5.0f);  // flat in z
  const PositionDecode d = position_decode_for(lo, hi);
  EXPECT_EQ(d.offset, lo);
  EXPECT_EQ(d.scale, glm::vec3(10.0f, 0.5f, 1.0f));
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  uint8_t bytes[8];
  for (int i = 0; i < 100000; ++i) {
    CornerValues v;
    v.position = lo + (hi - lo) * glm::vec3(u(rng), u(rng), u(rng));
    if (i == 0) v.position = lo;
    if (i == 1) v.position = hi;
    write_vertex(l, v, d, bytes);
    const glm::vec3 back(read_attribute(l, bytes, "position", d));
    for (int k = 0; k < 3; ++k) {
      // Half a quantisation step, plus float rounding of the decode.
      const float bound = 0.5f * d.scale[k] / 65535.0f + 4e-7f * std::fabs(hi[k]);
      ASSERT_LE(std::fabs(back[k] - v.position[k]), bound) << i << " axis " << k;
    }
    EXPECT_EQ(bytes[6] | bytes[7], 0);  // w = 0
  }
}

TEST(VertexLayout, Oct16NormalsAreWithinAFewThousandthsOfADegree) {
  double worst = 0.0;
  for (const glm::vec3& n : unit_vectors()) {
    int16_t q[2];
    encode_oct16(n, q);
    worst = std::max(worst, angle_degrees(decode_oct16(q), n));
  }
  std::cout << "oct16 worst error " << worst << " degrees\n";
  // The step is 1/32767 of the octahedron's half-width; rounding to nearest
  // keeps the error under 0.0045 degrees (measured about 0.0036).
  EXPECT_LT(worst, 0.0045);
}

TEST(VertexLayout, Snorm8NormalsAndTangentsAreWithinHalfADegree) {
  ProgramOptions o;
  o.normal = NormalStorage::snorm8;
  const VertexLayout l = make_vertex_layout({"normal", "tangent"}, o);
  double worst = 0.0;
  uint8_t bytes[8];
  const PositionDecode d;
  for (const glm::vec3& n : unit_vectors()) {
    CornerValues v;
    v.normal = n;
    v.tangent = glm::vec4(n, -1.0f);
    write_vertex(l, v, d, bytes);
    worst = std::max(worst, angle_degrees(glm::vec3(read_attribute(l, bytes, "normal", d)), n));
    ASSERT_EQ(int8_t(bytes[3]), 0);
    ASSERT_EQ(int8_t(bytes[7]), -127);
  }
  std::cout << "snorm8 worst error " << worst << " degrees\n";
  // Steps of 1/127 per component: measured about 0.38 degrees at worst.
  EXPECT_LT(worst, 0.4);
  CornerValues v;  // default tangent: zero, w = +1
  write_vertex(l, v, d, bytes);
  EXPECT_EQ(int8_t(bytes[4]) | int8_t(bytes[5]) | int8_t(bytes[6]), 0);
  EXPECT_EQ(int8_t(bytes[7]), 127);
}

TEST(VertexLayout, HalfUvsAreWithinHalfPrecision) {
  ProgramOptions o;
  o.uv = UvStorage::float16;
  const VertexLayout l = make_vertex_layout({"uv0", "uv1"}, o);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-8.0f, 8.0f);
  uint8_t bytes[8];
  const PositionDecode d;
  for (int i = 0; i < 100000; ++i) {
    CornerValues v;
    v.uv0 = glm::vec2(u(rng), u(rng) / 1000.0f);
    v.uv1 = glm::vec2(u(rng), 0.0f);
    write_vertex(l, v, d, bytes);
    const glm::vec4 a = read_attribute(l, bytes, "uv0", d);
    for (int k = 0; k < 2; ++k) {
      // Round to nearest: half an ulp, 2^-11 relative; 2^-25 absolute for subnormals.
      const float bound = std::max(std::fabs(v.uv0[k]) * 0x1p-11f, 0x1p-25f);
      ASSERT_LE(std::fabs(a[k] - v.uv0[k]), bound) << v.uv0[k];
    }
  }
  EXPECT_EQ(encode_half(-0.0f), encode_half(0.0f));  // corners deduplicate
  EXPECT_EQ(decode_half(encode_half(1.0f)), 1.0f);
  EXPECT_EQ(encode_half(65504.0f), 0x7bff);
}

TEST(VertexLayout, Unorm8ColoursRoundToNearestAndMissingAttributesHaveDefaults) {
  ProgramOptions o;
  o.color = ColorStorage::unorm8;
  const VertexLayout l = make_vertex_layout({"color0"}, o);
  uint8_t bytes[4];
  const PositionDecode d;
  for (int i = 0; i <= 1000; ++i) {
    CornerValues v;
    const float c = float(i) / 1000.0f;
    v.color0 = glm::vec4(c, 1.0f - c, 0.5f, 2.0f);
    write_vertex(l, v, d, bytes);
    EXPECT_LE(std::fabs(float(bytes[0]) / 255.0f - c), 0.5f / 255.0f + 1e-7f);
    EXPECT_EQ(bytes[3], 255);  // clamped
  }
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  m.add_face({0, 1, 2}, {}, {});
  const CornerValues v = corner_values(m, 1, glm::vec3(0, 0, 1));
  EXPECT_EQ(v.position, glm::vec3(1, 0, 0));
  EXPECT_EQ(v.normal, glm::vec3(0, 0, 1));
  EXPECT_EQ(v.tangent, glm::vec4(0, 0, 0, 1));
  EXPECT_EQ(v.uv0, glm::vec2(0.0f));
  EXPECT_EQ(v.uv1, glm::vec2(0.0f));
  EXPECT_EQ(v.color0, glm::vec4(1.0f));
}

}  // namespace
}  // namespace kiln
