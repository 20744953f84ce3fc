// A mesh export's defaults: every attribute the mesh has, in compact storage,
// meshopt_zstd; "precision": "float32" and the explicit keys. Checked on the
// GeoBuffer a pack gives back and on the preview.
#include <algorithm>
#include <cmath>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "baker/bake/export_options.h"
#include "baker/bake/preview.h"
#include "baker/mesh/primitives.h"
#include "formats/pack/pack_reader.h"
#include "formats/pack/pack_writer.h"
#include "packer/pack_builder.h"
#include "packer/pack_records.h"
#include "packer/vertex_layout.h"
#include "support/mesh_fixtures.h"

namespace {

using kiln::GeoBuffer;
using kiln::Mesh;
using kiln::VertexFormat;
using nlohmann::json;

// A torus (its inner side occluded) with ambient-occlusion colours,
// MikkTSpace tangents and a second UV set reaching past 1 (where half floats
// are coarser).
const Mesh& rich_mesh() {
  static const Mesh mesh = [] {
    Mesh m = kiln::make_torus(1.0f, 0.4f, 16, 32, 0.0f, 360.0f);
    m = kiln::test::run_mesh_op("mesh.ao", m, {{"rays", 16}});
    m = kiln::test::run_mesh_op("mesh.tangents", m, json::object());
    m.corner_uv1.resize(m.corner_count());
    for (size_t c = 0; c < m.corner_count(); ++c)
      m.corner_uv1[c] = m.corner_uv0[c] * 3.0f + glm::vec2(0.25f, 1.0f);
    return m;
  }();
  return mesh;
}

// The options of a static export declared with `vertex` (null: absent) and
// `compression`, and the errors reading them gave.
struct Read {
  kiln::ExportOptions options;
  kiln::Diagnostics diags;
  bool ok = false;
};
Read read_options(const json& vertex, const json& compression = nullptr) {
  kiln::ExportDecl x;
  x.name = "x";
  x.mesh = "m";
  x.vertex = vertex;
  x.compression = compression;
  x.pointer = "/exports/0";
  kiln::JsonDocument doc;
  doc.file = "p.kiln.json";
  Read r;
  r.ok = kiln::read_export_options(x, doc, r.diags, r.options);
  return r;
}

// The export's one GeoBuffer as a pack stores and gives it back, and the
// chunk's codec.
struct Packed {
  GeoBuffer geo;
  kiln::Codec codec{};
};
Packed through_pack(const Mesh& mesh, const kiln::ExportOptions& o) {
  std::vector<GeoBuffer> gbs = kiln::build_program(mesh, o.program);
  EXPECT_EQ(gbs.size(), 1u);
  const kiln::PackMeshExport e{"x", o.program.program, gbs, {nullptr}, o.compression};
  const std::vector<uint8_t> bytes = kiln::build_pack(kiln::assemble_pack("p", {e}, {}));
  const kiln::PackReader r{std::span<const uint8_t>(bytes)};
  const size_t i = r.find("geo/x/0").value();
  const std::vector<uint8_t> chunk = r.decode(i);
  return {kiln::decode_geobuffer(chunk), r.chunk(i).codec};
}

std::vector<std::pair<std::string, VertexFormat>> layout_of(const GeoBuffer& g) {
  std::vector<std::pair<std::string, VertexFormat>> out;
  for (const kiln::VertexAttribute& a : g.layout.attributes) out.emplace_back(a.semantic, a.format);
  return out;
}

glm::vec4 value(const GeoBuffer& g, uint32_t v, const char* semantic) {
  return kiln::read_attribute(g.layout, g.vertices.data() + size_t(v) * g.layout.stride, semantic,
                              g.position_decode);
}

// Half-float rounding error bound of value u: half a step of 10 mantissa bits.
float half_error(float u) {
  return std::ldexp(1.0f, std::max(std::ilogb(std::max(std::abs(u), 1e-4f)), -14) - 11);
}

// The worst angle between unit vectors, in degrees.
float degrees_between(glm::vec3 a, glm::vec3 b) {
  return glm::degrees(
      std::acos(std::clamp(glm::dot(glm::normalize(a), glm::normalize(b)), -1.0f, 1.0f)));
}

TEST(ExportDefaults, EveryAttributeOfTheMeshInCompactStorageAndMeshoptZstd) {
  const Read r = read_options(nullptr);
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.options.compression, kiln::GeoCompression::meshopt_zstd);
  const Packed p = through_pack(rich_mesh(), r.options);
  EXPECT_EQ(p.codec, kiln::Codec::MeshoptZstd);
  const std::vector<std::pair<std::string, VertexFormat>> want = {
      {"position", VertexFormat::Unorm16x4}, {"normal", VertexFormat::Snorm16x2},
      {"tangent", VertexFormat::Snorm8x4},   {"uv0", VertexFormat::Float16x2},
      {"uv1", VertexFormat::Float16x2},      {"color0", VertexFormat::Unorm8x4}};
  EXPECT_EQ(layout_of(p.geo), want);
  EXPECT_EQ(p.geo.layout.stride, 28u);
}

// Each corner of the mesh is some vertex of the GeoBuffer, within the
// documented error of each storage (docs/project-format.md).
TEST(ExportDefaults, EveryCornerSurvivesWithinItsQuantisationError) {
  const Mesh& m = rich_mesh();
  const GeoBuffer g = through_pack(m, read_options(nullptr).options).geo;
  const glm::vec3 extent = g.position_decode.scale;
  float worst_position = 0.0f;  // as a fraction of the axis' extent
  for (size_t c = 0; c < m.corner_count(); ++c) {
    const glm::vec3 pos = m.positions[m.corner_vertex[c]];
    bool found = false;
    for (uint32_t v = 0; v < g.vertex_count && !found; ++v) {
      const glm::vec3 d = glm::abs(glm::vec3(value(g, v, "position")) - pos) / extent;
      const float fraction = std::max({d.x, d.y, d.z});
      // 1e-6: float rounding of the decode (offset + scale * q / 65535).
      if (fraction > 0.5f / 65535.0f + 1e-6f) continue;
      const glm::vec4 t = value(g, v, "tangent");
      const glm::vec2 uv0(value(g, v, "uv0")), uv1(value(g, v, "uv1"));
      const glm::vec4 color = value(g, v, "color0");
      bool same = degrees_between(glm::vec3(value(g, v, "normal")), m.corner_normal[c]) < 0.01f &&
                  degrees_between(glm::vec3(t), glm::vec3(m.corner_tangent[c])) < 0.5f &&
                  t.w == m.corner_tangent[c].w;
      for (int k = 0; k < 2; ++k) {
        same = same && std::abs(uv0[k] - m.corner_uv0[c][k]) <= half_error(m.corner_uv0[c][k]);
        same = same && std::abs(uv1[k] - m.corner_uv1[c][k]) <= half_error(m.corner_uv1[c][k]);
      }
      for (int k = 0; k < 4; ++k)
        same = same && std::abs(color[k] - m.corner_color[c][k]) <= 0.5f / 255.0f + 1e-6f;
      if (same) {
        found = true;
        worst_position = std::max(worst_position, fraction);
      }
    }
    ASSERT_TRUE(found) << "corner " << c << " has no vertex within the quantisation error";
  }
  EXPECT_GT(worst_position, 0.0f) << "positions were quantised";
  EXPECT_LE(worst_position, 0.5f / 65535.0f + 1e-6f);
}

TEST(ExportDefaults, Float32PrecisionKeepsEveryAttributeExactly) {
  const Read r = read_options({{"precision", "float32"}});
  ASSERT_TRUE(r.ok);
  EXPECT_EQ(r.options.compression, kiln::GeoCompression::meshopt_zstd);
  const Mesh& m = rich_mesh();
  const GeoBuffer g = through_pack(m, r.options).geo;
  const std::vector<std::pair<std::string, VertexFormat>> want = {
      {"position", VertexFormat::Float32x3}, {"normal", VertexFormat::Float32x3},
      {"tangent", VertexFormat::Float32x4},  {"uv0", VertexFormat::Float32x2},
      {"uv1", VertexFormat::Float32x2},      {"color0", VertexFormat::Float32x4}};
  EXPECT_EQ(layout_of(g), want);
  for (size_t c = 0; c < m.corner_count(); c += 7) {
    bool found = false;
    for (uint32_t v = 0; v < g.vertex_count && !found; ++v)
      found = glm::vec3(value(g, v, "position")) == m.positions[m.corner_vertex[c]] &&
              glm::vec3(value(g, v, "normal")) == m.corner_normal[c] &&
              value(g, v, "tangent") == m.corner_tangent[c] &&
              glm::vec2(value(g, v, "uv1")) == m.corner_uv1[c] &&
              value(g, v, "color0") == m.corner_color[c];
    EXPECT_TRUE(found) << "corner " << c;
  }
}

TEST(ExportDefaults, ExplicitKeysOverrideThePrecisionAndTheAttributeSet) {
  const Read a = read_options({{"precision", "float32"}, {"normal", "oct16"}});
  ASSERT_TRUE(a.ok);
  const GeoBuffer ga = through_pack(rich_mesh(), a.options).geo;
  EXPECT_EQ(ga.layout.find("position")->format, VertexFormat::Float32x3);
  EXPECT_EQ(ga.layout.find("normal")->format, VertexFormat::Snorm16x2);
  EXPECT_EQ(ga.layout.find("tangent")->format, VertexFormat::Snorm8x4);  // follows the normals
  EXPECT_EQ(ga.layout.find("color0")->format, VertexFormat::Float32x4);

  const Read b = read_options({{"attributes", {"position", "uv1"}}}, "zstd");
  ASSERT_TRUE(b.ok);
  const Packed pb = through_pack(rich_mesh(), b.options);
  EXPECT_EQ(pb.codec, kiln::Codec::Zstd);
  const std::vector<std::pair<std::string, VertexFormat>> want = {
      {"position", VertexFormat::Unorm16x4}, {"uv1", VertexFormat::Float16x2}};
  EXPECT_EQ(layout_of(pb.geo), want);
}

TEST(ExportDefaults, DynamicPositionsStayFloat32UnlessAsked) {
  EXPECT_EQ(read_options(nullptr).options.program.position, kiln::PositionStorage::unorm16);
  kiln::ExportDecl x;
  x.name = "x";
  x.mesh = "m";
  x.program = "dynamic";
  kiln::JsonDocument doc;
  kiln::Diagnostics diags;
  kiln::ExportOptions d;
  ASSERT_TRUE(kiln::read_export_options(x, doc, diags, d));
  EXPECT_EQ(d.program.position, kiln::PositionStorage::float32);
  EXPECT_EQ(d.program.normal, kiln::NormalStorage::oct16);
  EXPECT_EQ(d.compression, kiln::GeoCompression::meshopt_zstd);
  x.vertex = {{"position", "unorm16"}};
  kiln::ExportOptions asked;
  ASSERT_TRUE(kiln::read_export_options(x, doc, diags, asked));
  EXPECT_EQ(asked.program.position, kiln::PositionStorage::unorm16);
}

TEST(ExportDefaults, AMeshWithoutTangentsUvsOrColoursStoresPositionAndNormal) {
  const Mesh cube = kiln::make_cube(glm::vec3(1.0f), glm::ivec3(1));
  Mesh bare = cube;
  bare.corner_uv0.clear();
  const GeoBuffer g = through_pack(bare, read_options(nullptr).options).geo;
  const std::vector<std::pair<std::string, VertexFormat>> want = {
      {"position", VertexFormat::Unorm16x4}, {"normal", VertexFormat::Snorm16x2}};
  EXPECT_EQ(layout_of(g), want);
}

TEST(ExportDefaults, BadPrecisionIsAnErrorAtItsPointer) {
  const Read r = read_options({{"precision", "half"}});
  EXPECT_FALSE(r.ok);
  ASSERT_EQ(r.diags.error_count(), 1u);
  const std::string message = r.diags.all().at(0).format();
  EXPECT_NE(message.find("/exports/0/vertex/precision"), std::string::npos) << message;
  EXPECT_NE(message.find("compact"), std::string::npos) << message;
  EXPECT_NE(message.find("float32"), std::string::npos) << message;
}

TEST(ExportDefaults, HalfFloatOverflowIsAnErrorNotInfinity) {
  Mesh m = kiln::make_cube(glm::vec3(1.0f), glm::ivec3(1));
  m.corner_uv0[3] = glm::vec2(1e6f, 0.0f);
  try {
    kiln::build_program(m, read_options(nullptr).options.program);
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("beyond the range of half floats"), std::string::npos)
        << e.what();
  }
}

// The preview shows the decoded GeoBuffer: colours, both UV sets and, under a
// normal map, the mesh's own tangents (rotated here so that MikkTSpace on the
// preview could not give them).
TEST(ExportDefaults, PreviewCarriesColoursUv1AndTheMeshsOwnTangents) {
  Mesh m = rich_mesh();
  for (size_t c = 0; c < m.corner_count(); ++c) {
    const glm::vec3 t = glm::cross(m.corner_normal[c], glm::vec3(m.corner_tangent[c]));
    m.corner_tangent[c] = glm::vec4(glm::normalize(t), m.corner_tangent[c].w);
  }
  const std::vector<GeoBuffer> gbs = kiln::build_program(m, read_options(nullptr).options.program);
  auto texture = std::make_shared<kiln::Texture>();
  kiln::Material normal_mapped;
  normal_mapped.name = "mat";
  normal_mapped.normal = {texture, kiln::Hash128{}};
  const kiln::GltfMesh mesh =
      kiln::preview_gltf_mesh({"x", "static", "m", "hash", &gbs, {&normal_mapped}, true});
  const kiln::GltfPrimitive& p = mesh.primitives.at(0);
  ASSERT_EQ(p.positions.size(), gbs[0].vertex_count);
  ASSERT_EQ(p.colors.size(), p.positions.size());
  ASSERT_EQ(p.uv1.size(), p.positions.size());
  ASSERT_EQ(p.tangents.size(), p.positions.size());
  for (uint32_t v = 0; v < gbs[0].vertex_count; ++v) {
    EXPECT_EQ(p.tangents[v], value(gbs[0], v, "tangent")) << v;
    EXPECT_EQ(p.colors[v], value(gbs[0], v, "color0")) << v;
    EXPECT_EQ(p.uv1[v], glm::vec2(value(gbs[0], v, "uv1"))) << v;
  }
}

}  // namespace
