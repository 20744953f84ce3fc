// The tangent handedness checker (tests/tools/tangent_frames.h) that the
// `tangent_frames_previews` test runs over every baked preview and pack: it
// passes frames whose bitangent points up the texture, catches every corner
// of a flipped one, and reads each form kiln writes (plain, quantised and
// Draco glTF; packs with quantised layouts, Draco chunks and dynamic streams),
// so that its verdict on the previews cannot pass by not looking.
#include "tests/tools/tangent_frames.h"

#include <cmath>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include "formats/gltf/gltf_writer.h"
#include "formats/pack/pack_chunks.h"
#include "formats/pack/pack_writer.h"
#include "packer/vertex_layout.h"
#include "support/glb_reading.h"
#include "support/temp_dir.h"

namespace kiln::test {
namespace {

// A 2 x 2 quad in the plane z = 3 facing +z, its texture upright: v grows
// downwards, so -dP/dv is +y. `mirrored` flips u (the texture reads
// right to left), which turns the tangent to -x and needs w = -1.
struct Quad {
  std::vector<glm::vec3> positions, normals;
  std::vector<glm::vec4> tangents;
  std::vector<glm::vec2> uvs;
  std::vector<uint32_t> indices{0, 1, 2, 0, 2, 3};
};

Quad upright_quad(bool mirrored = false) {
  Quad q;
  const glm::vec2 uv[4] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  for (const glm::vec2& t : uv) {
    const float x = mirrored ? 1.0f - t.x : t.x;
    q.positions.push_back(glm::vec3(5.0f, -2.0f, 3.0f) + 2.0f * glm::vec3(x, 1.0f - t.y, 0.0f));
    q.normals.emplace_back(0, 0, 1);
    q.tangents.push_back(mirrored ? glm::vec4(-1, 0, 0, -1) : glm::vec4(1, 0, 0, 1));
    q.uvs.push_back(t);
  }
  return q;
}

Quad with_negated_w(Quad q) {
  for (glm::vec4& t : q.tangents) t.w = -t.w;
  return q;
}

FramePrimitive frames_of(const Quad& q) {
  FramePrimitive f;
  for (size_t i = 0; i < q.positions.size(); ++i) {
    f.positions.emplace_back(q.positions[i]);
    f.normals.emplace_back(q.normals[i]);
    f.tangents.emplace_back(q.tangents[i]);
    f.uvs.emplace_back(q.uvs[i]);
  }
  f.indices = q.indices;
  return f;
}

TEST(TangentFrames, BitangentUpTheTextureIsRightOnEveryCorner) {
  const FrameCounts c = check_frames(frames_of(upright_quad()));
  EXPECT_EQ(c.checked, 6u);
  EXPECT_EQ(c.wrong, 0u);
  EXPECT_EQ(c.tangent_reversed, 0u);
  EXPECT_EQ(c.skipped(), 0u);
  EXPECT_NEAR(c.min_cosine, 1.0, 1e-12);
}

TEST(TangentFrames, NegatedWIsWrongOnEveryCorner) {
  const FrameCounts c = check_frames(frames_of(with_negated_w(upright_quad())));
  EXPECT_EQ(c.checked, 6u);
  EXPECT_EQ(c.wrong, 6u);
  EXPECT_EQ(c.wrong_at_fold, 0u);
  EXPECT_NEAR(c.min_cosine, -1.0, 1e-12);
}

TEST(TangentFrames, TangentReversedWithItsWIsCaughtThoughTheBitangentIsRight) {
  Quad q = upright_quad();
  for (glm::vec4& t : q.tangents) t = -t;  // xyz toward -u, w = -1: the same bitangent
  const FrameCounts c = check_frames(frames_of(q));
  EXPECT_EQ(c.checked, 6u);
  EXPECT_EQ(c.wrong, 0u);
  EXPECT_EQ(c.tangent_reversed, 6u);
}

TEST(TangentFrames, TangentReversedAloneIsWrongTwice) {
  Quad q = upright_quad();
  for (glm::vec4& t : q.tangents) t = glm::vec4(-glm::vec3(t), t.w);
  const FrameCounts c = check_frames(frames_of(q));
  EXPECT_EQ(c.wrong, 6u);
  EXPECT_EQ(c.tangent_reversed, 6u);
}

TEST(TangentFrames, MirroredIslandIsRightWithNegativeW) {
  EXPECT_EQ(check_frames(frames_of(upright_quad(true))).wrong, 0u);
  EXPECT_EQ(check_frames(frames_of(upright_quad(true))).tangent_reversed, 0u);
  EXPECT_EQ(check_frames(frames_of(with_negated_w(upright_quad(true)))).wrong, 6u);
}

TEST(TangentFrames, VerdictDoesNotDependOnWinding) {
  Quad q = upright_quad();
  q.indices = {0, 2, 1, 0, 3, 2};
  EXPECT_EQ(check_frames(frames_of(q)).wrong, 0u);
  EXPECT_EQ(check_frames(frames_of(with_negated_w(q))).wrong, 6u);
}

TEST(TangentFrames, TrianglesWithoutUvAreaOrSpatialAreaAreSkippedAndCounted) {
  Quad q = upright_quad();
  // A triangle whose three UVs lie on one line, and one with a corner twice.
  q.positions.push_back(q.positions[2]);
  q.normals.emplace_back(0, 0, 1);
  q.tangents.emplace_back(1, 0, 0, -1);  // wrong, but there is nothing to measure it against
  q.uvs.emplace_back(0.5f, 0.0f);
  q.indices.insert(q.indices.end(), {0, 1, 4});
  q.indices.insert(q.indices.end(), {0, 0, 2});
  const FrameCounts c = check_frames(frames_of(q));
  EXPECT_EQ(c.checked, 6u);
  EXPECT_EQ(c.wrong, 0u);
  EXPECT_EQ(c.skipped_uv, 3u);
  EXPECT_EQ(c.skipped_degenerate, 3u);
}

TEST(TangentFrames, VertexSharedByOppositeUvOrientationsIsReportedAsAFold) {
  // Two triangles share the edge 1-2 on y = 0; the lower one's texture is
  // mirrored across it (v runs the other way), so -dP/dv is +y above and -y
  // below, and no single frame at vertices 1 and 2 suits both.
  FramePrimitive f;
  f.positions = {{0, 1, 0}, {0, 0, 0}, {1, 0, 0}, {0, -1, 0}};
  f.uvs = {{0, 0}, {0, 1}, {1, 1}, {0, 0}};
  f.normals.assign(4, glm::dvec3(0, 0, 1));
  f.tangents = {{1, 0, 0, 1}, {1, 0, 0, 1}, {1, 0, 0, 1}, {1, 0, 0, -1}};
  f.indices = {0, 1, 2, 1, 3, 2};
  const FrameCounts c = check_frames(f);
  EXPECT_EQ(c.checked, 6u);
  EXPECT_EQ(c.wrong, 2u);  // the lower triangle at vertices 1 and 2
  EXPECT_EQ(c.wrong_at_fold, 2u);
}

GltfDocument document_of(const Quad& q) {
  GltfPrimitive p;
  p.positions = q.positions;
  p.normals = q.normals;
  p.tangents = q.tangents;
  p.uv0 = q.uvs;
  p.indices = q.indices;
  GltfDocument d;
  d.meshes.push_back({"quad", {p}, nullptr});
  d.nodes.push_back({"quad", 0, nullptr});
  return d;
}

std::filesystem::path write_file(const TempDir& dir, const std::string& name,
                                 const std::vector<uint8_t>& bytes) {
  return dir.write(name, std::string(bytes.begin(), bytes.end()));
}

TEST(TangentFrames, ReadsPlainQuantizedAndDracoGlb) {
  const TempDir dir;
  const struct {
    const char* name;
    GltfWriteOptions options;
  } variants[] = {{"plain", {}},
                  {"quantized", {.quantize = true}},
                  {"draco", {.draco = true}},
                  {"draco-quantized", {.draco = true, .quantize = true}}};
  for (const auto& v : variants) {
    SCOPED_TRACE(v.name);
    const FileReport right = check_gltf_file(write_file(
        dir, std::string(v.name) + ".glb", build_glb(document_of(upright_quad()), v.options)));
    EXPECT_EQ(right.error, "");
    EXPECT_EQ(right.counts.checked, 6u);
    EXPECT_EQ(right.counts.wrong, 0u);
    EXPECT_GT(right.counts.min_cosine, 0.99);
    const FileReport flipped = check_gltf_file(
        write_file(dir, std::string(v.name) + "-flipped.glb",
                   build_glb(document_of(with_negated_w(upright_quad())), v.options)));
    EXPECT_EQ(flipped.error, "");
    EXPECT_EQ(flipped.counts.checked, 6u);
    EXPECT_EQ(flipped.counts.wrong, 6u);
  }
}

TEST(TangentFrames, ReadsGltfWithItsBin) {
  const TempDir dir;
  for (const GltfFile& f : build_gltf(document_of(upright_quad()), "quad"))
    write_file(dir, f.name, f.bytes);
  const FileReport r = check_gltf_file(dir.path() / "quad.gltf");
  EXPECT_EQ(r.error, "");
  EXPECT_EQ(r.counts.checked, 6u);
  EXPECT_EQ(r.counts.wrong, 0u);
}

// The GLB of `glb` with its node 0 given `node` members.
std::vector<uint8_t> with_node(const std::vector<uint8_t>& glb, const nlohmann::json& node) {
  Glb g = parse_glb(std::string(glb.begin(), glb.end()));
  g.json["nodes"][0].update(node);
  std::string text = g.json.dump();
  while (text.size() % 4) text.push_back(' ');
  while (g.bin.size() % 4) g.bin.push_back(0);
  std::vector<uint8_t> out;
  auto u32 = [&](uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(uint8_t(v >> (8 * i)));
  };
  out.insert(out.end(), {'g', 'l', 'T', 'F'});
  u32(2);
  u32(uint32_t(12 + 8 + text.size() + 8 + g.bin.size()));
  u32(uint32_t(text.size()));
  out.insert(out.end(), {'J', 'S', 'O', 'N'});
  out.insert(out.end(), text.begin(), text.end());
  u32(uint32_t(g.bin.size()));
  out.insert(out.end(), {'B', 'I', 'N', 0});
  out.insert(out.end(), g.bin.begin(), g.bin.end());
  return out;
}

TEST(TangentFrames, RotatingNonUniformlyScalingNodeKeepsTheVerdict) {
  // 120 degrees about z after a scale of (3, 0.25, 1): a checker that moved
  // tangents but not positions (or the reverse) into world space would see
  // the bitangent 120 degrees off -dP/dv, on the wrong side.
  const nlohmann::json node = {
      {"rotation", {0.0, 0.0, std::sin(std::numbers::pi / 3), std::cos(std::numbers::pi / 3)}},
      {"scale", {3.0, 0.25, 1.0}}};
  const TempDir dir;
  const FileReport right = check_gltf_file(
      write_file(dir, "right.glb", with_node(build_glb(document_of(upright_quad())), node)));
  EXPECT_EQ(right.error, "");
  EXPECT_EQ(right.counts.checked, 6u);
  EXPECT_EQ(right.counts.wrong, 0u);
  const FileReport flipped = check_gltf_file(write_file(
      dir, "flipped.glb", with_node(build_glb(document_of(with_negated_w(upright_quad()))), node)));
  EXPECT_EQ(flipped.counts.wrong, 6u);
}

TEST(TangentFrames, MirroringNodeIsSkippedWithANoteNotPassed) {
  const TempDir dir;
  const FileReport r = check_gltf_file(
      write_file(dir, "mirror.glb",
                 with_node(build_glb(document_of(upright_quad())), {{"scale", {-1.0, 1.0, 1.0}}})));
  EXPECT_EQ(r.counts.checked, 0u);
  EXPECT_EQ(r.counts.skipped_other, 6u);
  ASSERT_EQ(r.notes.size(), 1u);
  EXPECT_NE(r.notes[0].find("mirrors"), std::string::npos) << r.notes[0];
}

// A static GeoBuffer chunk of the quad in kiln's quantised layout: unorm16
// positions, octahedral snorm16 normals, snorm8 tangents, float16 UVs.
std::vector<uint8_t> quantized_static_chunk(const Quad& q) {
  GeoBufferChunk g;
  g.program = "static";
  g.attributes = {{AttributeSemantic::Position, AttributeFormat::Unorm16x4, 0},
                  {AttributeSemantic::Normal, AttributeFormat::Snorm16x2, 8},
                  {AttributeSemantic::Tangent, AttributeFormat::Snorm8x4, 12},
                  {AttributeSemantic::Uv0, AttributeFormat::Float16x2, 16}};
  g.stride = 20;
  g.vertex_count = uint32_t(q.positions.size());
  g.index_count = uint32_t(q.indices.size());
  const glm::vec3 lo(5, -2, 3), extent(2, 2, 1);  // z is flat: scale 1
  std::vector<uint8_t> vertices(size_t(g.stride) * g.vertex_count, 0);
  for (size_t i = 0; i < q.positions.size(); ++i) {
    uint8_t* v = vertices.data() + i * g.stride;
    for (int c = 0; c < 3; ++c) {
      const uint16_t p = encode_unorm16((q.positions[i][c] - lo[c]) / extent[c]);
      std::memcpy(v + 2 * c, &p, 2);
    }
    int16_t oct[2];
    encode_oct16(q.normals[i], oct);
    std::memcpy(v + 8, oct, 4);
    for (int c = 0; c < 4; ++c) v[12 + c] = uint8_t(encode_snorm8(q.tangents[i][c]));
    for (int c = 0; c < 2; ++c) {
      const uint16_t h = encode_half(q.uvs[i][c]);
      std::memcpy(v + 16 + 2 * c, &h, 2);
    }
  }
  for (int c = 0; c < 3; ++c) {
    g.position_offset[c] = lo[c];
    g.position_scale[c] = extent[c];
    g.bounds_min[c] = lo[c];
    g.bounds_max[c] = lo[c] + (c < 2 ? extent[c] : 0.0f);
  }
  std::vector<uint8_t> indices;
  for (uint32_t i : q.indices) indices.insert(indices.end(), {uint8_t(i), uint8_t(i >> 8)});
  g.vertices = vertices;
  g.indices = indices;
  return encode_geobuffer_chunk(g);
}

// A dynamic GeoBuffer chunk of the quad: float positions in the vertex
// buffer, the other attributes in its `attributes` stream.
std::vector<uint8_t> dynamic_chunk(const Quad& q) {
  GeoBufferChunk g;
  g.program = "dynamic";
  g.flags = kGeoFlagDynamic;
  g.attributes = {{AttributeSemantic::Position, AttributeFormat::Float32x3, 0}};
  g.stride = 12;
  g.vertex_count = uint32_t(q.positions.size());
  g.index_count = uint32_t(q.indices.size());
  std::vector<uint8_t> vertices(size_t(g.stride) * g.vertex_count), stream;
  std::memcpy(vertices.data(), q.positions.data(), vertices.size());
  for (size_t i = 0; i < q.positions.size(); ++i) {
    const auto* n = reinterpret_cast<const uint8_t*>(&q.normals[i]);
    const auto* t = reinterpret_cast<const uint8_t*>(&q.tangents[i]);
    const auto* u = reinterpret_cast<const uint8_t*>(&q.uvs[i]);
    stream.insert(stream.end(), n, n + 12);
    stream.insert(stream.end(), t, t + 16);
    stream.insert(stream.end(), u, u + 8);
  }
  for (int c = 0; c < 3; ++c) {
    g.bounds_min[c] = c == 2 ? 3.0f : c == 0 ? 5.0f : -2.0f;
    g.bounds_max[c] = c == 2 ? 3.0f : c == 0 ? 7.0f : 0.0f;
  }
  std::vector<uint8_t> indices;
  for (uint32_t i : q.indices) indices.insert(indices.end(), {uint8_t(i), uint8_t(i >> 8)});
  g.vertices = vertices;
  g.indices = indices;
  g.streams.push_back({"attributes",
                       {{AttributeSemantic::Normal, AttributeFormat::Float32x3, 0},
                        {AttributeSemantic::Tangent, AttributeFormat::Float32x4, 12},
                        {AttributeSemantic::Uv0, AttributeFormat::Float32x2, 28}},
                       36,
                       g.vertex_count,
                       stream});
  return encode_geobuffer_chunk(g);
}

std::filesystem::path pack_of(const TempDir& dir, const std::string& name, const Quad& q) {
  const std::filesystem::path path = dir.path() / (name + ".kpack");
  write_pack(path, {{"meta", ChunkKind::Meta, Codec::Zstd, {'{', '}'}},
                    {"geo/static/0", ChunkKind::GeoBuffer, Codec::Draco, quantized_static_chunk(q)},
                    {"geo/dynamic/0", ChunkKind::GeoBuffer, Codec::Zstd, dynamic_chunk(q)}});
  return path;
}

TEST(TangentFrames, ReadsPackVertexLayoutsDracoChunksAndDynamicStreams) {
  const TempDir dir;
  for (bool mirrored : {false, true}) {
    SCOPED_TRACE(mirrored ? "mirrored" : "upright");
    const FileReport right = check_kpack_file(pack_of(dir, "right", upright_quad(mirrored)));
    EXPECT_EQ(right.error, "");
    EXPECT_EQ(right.counts.checked, 12u);
    EXPECT_EQ(right.counts.wrong, 0u);
    EXPECT_GT(right.counts.min_cosine, 0.99);
    const FileReport flipped =
        check_kpack_file(pack_of(dir, "flipped", with_negated_w(upright_quad(mirrored))));
    EXPECT_EQ(flipped.error, "");
    EXPECT_EQ(flipped.counts.checked, 12u);
    EXPECT_EQ(flipped.counts.wrong, 12u);
  }
}

}  // namespace
}  // namespace kiln::test
