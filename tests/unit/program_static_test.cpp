// The `static` and `dynamic` GeoBuffer programs: deduplication (on quantised
// bytes), slots, index width, index range, geometry preservation, flat
// normals, storage options, the dynamic position stream, determinism.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <vector>

#include "packer/pack_records.h"
#include "packer/program_static.h"
#include "packer/vertex_layout.h"

namespace kiln {
namespace {

// A unit cube around the origin: 8 shared vertices, 6 quads with flat
// per-corner normals and per-face UVs. `material_of_face` picks each face's slot.
Mesh cube(std::array<uint32_t, 6> material_of_face = {0, 0, 0, 0, 0, 0}) {
  Mesh m;
  for (int i = 0; i < 8; ++i)
    m.positions.push_back(
        glm::vec3(i & 1 ? 1.0f : -1.0f, i & 2 ? 1.0f : -1.0f, i & 4 ? 1.0f : -1.0f));
  struct Face {
    std::array<uint32_t, 4> v;
    glm::vec3 n;
  };
  // Counter-clockwise seen from outside.
  const Face faces[6] = {
      {{0, 4, 6, 2}, {-1, 0, 0}}, {{1, 3, 7, 5}, {1, 0, 0}},  {{0, 1, 5, 4}, {0, -1, 0}},
      {{2, 6, 7, 3}, {0, 1, 0}},  {{0, 2, 3, 1}, {0, 0, -1}}, {{4, 5, 7, 6}, {0, 0, 1}},
  };
  for (int f = 0; f < 6; ++f) {
    const Face& fc = faces[f];
    m.add_face({fc.v[0], fc.v[1], fc.v[2], fc.v[3]}, {fc.n, fc.n, fc.n, fc.n},
               {{0, 0}, {1, 0}, {1, 1}, {0, 1}}, material_of_face[f]);
  }
  return m;
}

// A flat grid of (nx + 1) x (ny + 1) vertices, quads, no normals, no UVs.
Mesh grid(uint32_t nx, uint32_t ny) {
  Mesh m;
  for (uint32_t y = 0; y <= ny; ++y)
    for (uint32_t x = 0; x <= nx; ++x) m.positions.push_back(glm::vec3(float(x), float(y), 0.0f));
  for (uint32_t y = 0; y < ny; ++y)
    for (uint32_t x = 0; x < nx; ++x) {
      uint32_t a = y * (nx + 1) + x;
      m.add_face({a, a + 1, a + nx + 2, a + nx + 1}, {}, {});
    }
  return m;
}

// Position, normal and uv0 as float32, which most tests here read back as floats.
ProgramOptions float32_layout() {
  ProgramOptions o;
  o.attributes = {"position", "normal", "uv0"};
  use_float32_storage(o);
  return o;
}

uint32_t index_at(const GeoBuffer& g, size_t i) {
  if (g.index_size == 2) {
    uint16_t v;
    std::memcpy(&v, g.indices.data() + 2 * i, 2);
    return v;
  }
  uint32_t v;
  std::memcpy(&v, g.indices.data() + 4 * i, 4);
  return v;
}

glm::vec3 attribute3(const GeoBuffer& g, uint32_t vertex, const char* semantic) {
  const VertexAttribute* a = g.layout.find(semantic);
  float f[3];
  std::memcpy(f, g.vertices.data() + size_t(vertex) * g.layout.stride + a->offset, sizeof(f));
  return glm::vec3(f[0], f[1], f[2]);
}

glm::vec2 attribute2(const GeoBuffer& g, uint32_t vertex, const char* semantic) {
  const VertexAttribute* a = g.layout.find(semantic);
  float f[2];
  std::memcpy(f, g.vertices.data() + size_t(vertex) * g.layout.stride + a->offset, sizeof(f));
  return glm::vec2(f[0], f[1]);
}

void expect_indices_in_range(const GeoBuffer& g) {
  ASSERT_EQ(g.indices.size(), size_t(g.index_count) * g.index_size);
  ASSERT_EQ(g.vertices.size(), size_t(g.vertex_count) * g.layout.stride);
  for (size_t i = 0; i < g.index_count; ++i) ASSERT_LT(index_at(g, i), g.vertex_count) << i;
}

// A triangle as its three positions, rotated so the smallest comes first:
// equal for the same triangle with the same winding, whatever its first corner.
using Tri = std::array<std::array<float, 3>, 3>;
Tri canonical_tri(glm::vec3 a, glm::vec3 b, glm::vec3 c) {
  Tri t = {{{a.x, a.y, a.z}, {b.x, b.y, b.z}, {c.x, c.y, c.z}}};
  std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
  return t;
}

std::vector<Tri> source_triangles(const Mesh& m, uint32_t slot) {
  std::vector<Tri> out;
  for (size_t f = 0; f < m.face_count(); ++f) {
    if (m.face_material[f] != slot) continue;
    uint32_t b = m.face_begin[f];
    for (uint32_t i = 1; i + 1 < m.face_size(f); ++i)
      out.push_back(canonical_tri(m.positions[m.corner_vertex[b]],
                                  m.positions[m.corner_vertex[b + i]],
                                  m.positions[m.corner_vertex[b + i + 1]]));
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<Tri> buffer_triangles(const GeoBuffer& g) {
  std::vector<Tri> out;
  for (size_t i = 0; i + 2 < g.index_count; i += 3)
    out.push_back(canonical_tri(attribute3(g, index_at(g, i), "position"),
                                attribute3(g, index_at(g, i + 1), "position"),
                                attribute3(g, index_at(g, i + 2), "position")));
  std::sort(out.begin(), out.end());
  return out;
}

TEST(ProgramStatic, CubeHas24VerticesAnd36Indices) {
  Mesh m = cube();
  std::vector<GeoBuffer> out = build_static(m, float32_layout());
  ASSERT_EQ(out.size(), 1u);
  const GeoBuffer& g = out[0];
  EXPECT_EQ(g.program, "static");
  EXPECT_EQ(g.material, 0u);
  EXPECT_EQ(g.primitive, Primitive::Triangles);
  EXPECT_EQ(g.vertex_count, 24u);
  EXPECT_EQ(g.index_count, 36u);
  EXPECT_EQ(g.index_size, 2u);
  EXPECT_EQ(g.layout.stride, 32u);
  ASSERT_NE(g.layout.find("position"), nullptr);
  EXPECT_EQ(g.layout.find("position")->offset, 0u);
  EXPECT_EQ(g.layout.find("normal")->offset, 12u);
  EXPECT_EQ(g.layout.find("uv0")->offset, 24u);
  EXPECT_EQ(g.layout.find("uv0")->format, VertexFormat::Float32x2);
  EXPECT_EQ(g.layout.find("tangent"), nullptr);
  EXPECT_EQ(g.bounds_min, glm::vec3(-1.0f));
  EXPECT_EQ(g.bounds_max, glm::vec3(1.0f));
  expect_indices_in_range(g);
  EXPECT_EQ(buffer_triangles(g), source_triangles(m, 0));
  // Each triangle's corners carry their face's normal.
  for (size_t i = 0; i < g.index_count; i += 3) {
    glm::vec3 n = attribute3(g, index_at(g, i), "normal");
    EXPECT_EQ(attribute3(g, index_at(g, i + 1), "normal"), n);
    EXPECT_EQ(attribute3(g, index_at(g, i + 2), "normal"), n);
  }
}

TEST(ProgramStatic, OneGeoBufferPerUsedSlotInSlotOrder) {
  Mesh m = cube({2, 0, 2, 0, 0, 2});  // slot 1 unused
  std::vector<GeoBuffer> out = build_static(m, float32_layout());
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].material, 0u);
  EXPECT_EQ(out[1].material, 2u);
  for (const GeoBuffer& g : out) {
    EXPECT_EQ(g.vertex_count, 12u);
    EXPECT_EQ(g.index_count, 18u);
    expect_indices_in_range(g);
    EXPECT_EQ(buffer_triangles(g), source_triangles(m, g.material));
  }
}

TEST(ProgramStatic, LargeMeshSwitchesTo32BitIndices) {
  Mesh m = grid(256, 255);  // 257 * 256 = 65792 vertices
  std::vector<GeoBuffer> out = build_static(m, float32_layout());
  ASSERT_EQ(out.size(), 1u);
  const GeoBuffer& g = out[0];
  EXPECT_EQ(g.vertex_count, 65792u);
  EXPECT_EQ(g.index_size, 4u);
  EXPECT_EQ(g.index_count, 256u * 255u * 6u);
  expect_indices_in_range(g);
  EXPECT_EQ(buffer_triangles(g), source_triangles(m, 0));

  std::vector<GeoBuffer> small = build_static(grid(255, 255), float32_layout());  // 65536 vertices
  EXPECT_EQ(small[0].vertex_count, 65536u);
  EXPECT_EQ(small[0].index_size, 4u);
  std::vector<GeoBuffer> fits =
      build_static(grid(254, 256), float32_layout());  // 255 * 257 = 65535 vertices
  EXPECT_EQ(fits[0].vertex_count, 65535u);
  EXPECT_EQ(fits[0].index_size, 2u);
  expect_indices_in_range(fits[0]);
}

TEST(ProgramStatic, MissingNormalsAreFlatAndMissingUvsZero) {
  // One tilted, non-square quad and a pentagon, no normals, no UVs.
  Mesh m;
  m.positions = {{0, 0, 0}, {2, 0, 0},    {2, 1, 1},    {0, 1, 1},   {5, 0, 0},
                 {6, 0, 0}, {6.5f, 1, 0}, {5.5f, 2, 0}, {4.5f, 1, 0}};
  m.add_face({0, 1, 2, 3}, {}, {});
  m.add_face({4, 5, 6, 7, 8}, {}, {});
  std::vector<GeoBuffer> out = build_static(m, float32_layout());
  ASSERT_EQ(out.size(), 1u);
  const GeoBuffer& g = out[0];
  EXPECT_EQ(g.vertex_count, 9u);
  EXPECT_EQ(g.index_count, 15u);
  EXPECT_EQ(buffer_triangles(g), source_triangles(m, 0));
  const glm::vec3 tilted = glm::normalize(glm::vec3(0, -1, 1));
  for (uint32_t v = 0; v < g.vertex_count; ++v) {
    glm::vec3 p = attribute3(g, v, "position");
    glm::vec3 n = attribute3(g, v, "normal");
    glm::vec3 want = p.x < 3 ? tilted : glm::vec3(0, 0, 1);
    EXPECT_NEAR(glm::length(n - want), 0.0f, 1e-6f) << v;
    EXPECT_EQ(attribute2(g, v, "uv0"), glm::vec2(0.0f));
  }
}

TEST(ProgramStatic, Deterministic) {
  Mesh m = cube({0, 1, 0, 1, 0, 1});
  std::vector<GeoBuffer> a = build_static(m, float32_layout());
  std::vector<GeoBuffer> b = build_static(m, float32_layout());
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_EQ(encode_geobuffer(a[i]), encode_geobuffer(b[i]));
  std::vector<GeoBuffer> big_a = build_static(grid(40, 30), float32_layout());
  std::vector<GeoBuffer> big_b = build_static(grid(40, 30), float32_layout());
  EXPECT_EQ(encode_geobuffer(big_a[0]), encode_geobuffer(big_b[0]));
}

TEST(ProgramStatic, OutputEncodesAsAPackRecord) {
  for (const GeoBuffer& g : build_static(cube(), float32_layout())) {
    GeoBuffer back = decode_geobuffer(encode_geobuffer(g));
    EXPECT_EQ(back.vertices, g.vertices);
    EXPECT_EQ(back.indices, g.indices);
    EXPECT_EQ(back.layout.find("uv0")->offset, 24u);
  }
}

TEST(ProgramStatic, EmptyAndInconsistentMeshes) {
  EXPECT_TRUE(build_static(Mesh{}).empty());
  Mesh bad = cube();
  bad.corner_vertex[3] = 99;
  EXPECT_THROW(build_static(bad), std::runtime_error);
}

// An L-shaped hexagon of area 3 whose first corner is reflex: a fan from it
// would cover area 4 with one flipped triangle. The buffer's triangles must
// tile the face exactly: all front-facing, summing to its area.
TEST(ProgramStatic, NonConvexFaceIsCoveredExactlyOnce) {
  Mesh m;
  m.positions = {{1, 1, 0}, {1, 2, 0}, {0, 2, 0}, {0, 0, 0}, {2, 0, 0}, {2, 1, 0}};
  m.add_face({0, 1, 2, 3, 4, 5}, {}, {});
  const std::vector<GeoBuffer> out = build_static(m, float32_layout());
  ASSERT_EQ(out.size(), 1u);
  const GeoBuffer& g = out[0];
  ASSERT_EQ(g.index_count, 12u);
  double area = 0.0;
  for (size_t i = 0; i < g.index_count; i += 3) {
    const glm::vec3 a = attribute3(g, index_at(g, i), "position");
    const glm::vec3 b = attribute3(g, index_at(g, i + 1), "position");
    const glm::vec3 c = attribute3(g, index_at(g, i + 2), "position");
    const double signed_area = 0.5 * glm::cross(b - a, c - a).z;
    EXPECT_GT(signed_area, 0.0) << "triangle " << i / 3;
    area += signed_area;
  }
  EXPECT_NEAR(area, 3.0, 1e-6);
}

// Triangles of a GeoBuffer with positions decoded through its layout.
std::vector<Tri> decoded_triangles(const GeoBuffer& g) {
  std::vector<Tri> out;
  auto pos = [&](size_t i) {
    return glm::vec3(read_attribute(g.layout,
                                    g.vertices.data() + size_t(index_at(g, i)) * g.layout.stride,
                                    "position", g.position_decode));
  };
  for (size_t i = 0; i + 2 < g.index_count; i += 3)
    out.push_back(canonical_tri(pos(i), pos(i + 1), pos(i + 2)));
  std::sort(out.begin(), out.end());
  return out;
}

TEST(ProgramStatic, IndexWidthSwitchesAt65536Vertices) {
  const GeoBuffer below = build_static(grid(254, 256))[0];  // 255 * 257 = 65535 vertices
  EXPECT_EQ(below.vertex_count, 65535u);
  EXPECT_EQ(below.index_size, 2u);
  const GeoBuffer at = build_static(grid(255, 255))[0];  // 256 * 256 = 65536 vertices
  EXPECT_EQ(at.vertex_count, 65536u);
  EXPECT_EQ(at.index_size, 4u);
  expect_indices_in_range(at);
}

TEST(ProgramStatic, QuantisedStorageKeepsGeometryAndBoundsAreDecoded) {
  Mesh m = cube({0, 0, 1, 1, 0, 1});
  m.corner_color.assign(m.corner_count(), glm::vec4(0.25f, 0.5f, 0.75f, 1.0f));
  ProgramOptions o;
  o.attributes = {"position", "normal", "tangent", "uv0", "color0"};
  o.position = PositionStorage::unorm16;
  o.normal = NormalStorage::oct16;
  o.uv = UvStorage::float16;
  o.color = ColorStorage::unorm8;
  const std::vector<GeoBuffer> out = build_static(m, o);
  ASSERT_EQ(out.size(), 2u);
  for (const GeoBuffer& g : out) {
    EXPECT_EQ(g.layout.stride, 24u);
    EXPECT_EQ(g.layout.find("position")->format, VertexFormat::Unorm16x4);
    EXPECT_EQ(g.position_decode.offset, glm::vec3(-1.0f));
    EXPECT_EQ(g.position_decode.scale, glm::vec3(2.0f));
    EXPECT_EQ(g.bounds_min, glm::vec3(-1.0f));
    EXPECT_EQ(g.bounds_max, glm::vec3(1.0f));
    EXPECT_EQ(decoded_triangles(g), source_triangles(m, g.material));
    const uint8_t* v = g.vertices.data();
    const glm::vec4 c = read_attribute(g.layout, v, "color0", g.position_decode);
    EXPECT_EQ(glm::round(c * 255.0f), glm::vec4(64, 128, 191, 255));
    // Missing tangents are zero with w = +1.
    EXPECT_EQ(read_attribute(g.layout, v, "tangent", g.position_decode), glm::vec4(0, 0, 0, 1));
    GeoBuffer back = decode_geobuffer(encode_geobuffer(g));
    EXPECT_EQ(back.position_decode.scale, g.position_decode.scale);
    EXPECT_EQ(back.vertices, g.vertices);
  }
}

// Without options: every attribute the mesh has, compact. The cube has
// normals and UVs; the grid neither, so it gets flat normals and no UVs.
TEST(ProgramStatic, DefaultOptionsStoreTheMeshsOwnAttributesCompactly) {
  const GeoBuffer g = build_static(cube())[0];
  ASSERT_EQ(g.layout.attributes.size(), 3u);
  EXPECT_EQ(g.layout.find("position")->format, VertexFormat::Unorm16x4);
  EXPECT_EQ(g.layout.find("normal")->format, VertexFormat::Snorm16x2);
  EXPECT_EQ(g.layout.find("uv0")->format, VertexFormat::Float16x2);
  EXPECT_EQ(g.layout.stride, 16u);
  EXPECT_EQ(decoded_triangles(g), source_triangles(cube(), 0));
  const GeoBuffer bare = build_static(grid(3, 2))[0];
  ASSERT_EQ(bare.layout.attributes.size(), 2u);
  EXPECT_EQ(bare.layout.attributes[1].semantic, "normal");
  EXPECT_EQ(bare.layout.stride, 12u);
}

TEST(ProgramStatic, CornersThatQuantiseEqualMerge) {
  // A quad as two triangles whose shared corners' normals differ by less than
  // a snorm8 step: 6 vertices as float32, 4 once quantised.
  Mesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  const glm::vec3 up(0, 0, 1), tilted = glm::normalize(glm::vec3(0, 1e-4f, 1));
  m.add_face({0, 1, 2}, {up, up, up}, {});
  m.add_face({0, 2, 3}, {tilted, tilted, tilted}, {});
  ProgramOptions o;
  o.attributes = {"position", "normal"};
  use_float32_storage(o);
  EXPECT_EQ(build_static(m, o)[0].vertex_count, 6u);
  o.normal = NormalStorage::snorm8;
  EXPECT_EQ(build_static(m, o)[0].vertex_count, 4u);
  o.normal = NormalStorage::oct16;
  EXPECT_EQ(build_static(m, o)[0].vertex_count, 6u);  // 1e-4 is a few oct16 steps
}

TEST(ProgramStatic, BadAttributeListsAreReported) {
  ProgramOptions o;
  o.attributes = {"normal", "uv0"};
  EXPECT_NE(std::string([&] {
              try {
                build_static(cube(), o);
              } catch (const std::runtime_error& e) {
                return std::string(e.what());
              }
              return std::string();
            }())
                .find("must include position"),
            std::string::npos);
  o.attributes = {"position", "uv7"};
  EXPECT_THROW(build_static(cube(), o), std::runtime_error);
  EXPECT_THROW(build_dynamic(cube(), o), std::runtime_error);
}

TEST(ProgramDynamic, PositionsHaveTheirOwnStreamAndTheSameTrianglesAsStatic) {
  Mesh m = cube({0, 1, 0, 1, 0, 1});
  ProgramOptions o = float32_layout();
  const std::vector<GeoBuffer> stat = build_static(m, o);
  const std::vector<GeoBuffer> dyn = build_dynamic(m, o);
  ASSERT_EQ(dyn.size(), stat.size());
  for (size_t i = 0; i < dyn.size(); ++i) {
    const GeoBuffer& d = dyn[i];
    const GeoBuffer& s = stat[i];
    EXPECT_EQ(d.program, "dynamic");
    EXPECT_TRUE(d.dynamic);
    EXPECT_FALSE(s.dynamic);
    EXPECT_EQ(d.material, s.material);
    ASSERT_EQ(d.layout.attributes.size(), 1u);
    EXPECT_EQ(d.layout.attributes[0].semantic, "position");
    EXPECT_EQ(d.layout.stride, 12u);
    ASSERT_EQ(d.streams.size(), 1u);
    const GeoStream& a = d.streams[0];
    EXPECT_EQ(a.name, "attributes");
    EXPECT_EQ(a.count, d.vertex_count);
    EXPECT_EQ(a.layout.find("normal")->offset, 0u);
    EXPECT_EQ(a.layout.find("uv0")->offset, 12u);
    EXPECT_EQ(a.layout.find("position"), nullptr);
    EXPECT_EQ(a.bytes.size(), size_t(a.count) * a.layout.stride);
    EXPECT_EQ(d.vertex_count, s.vertex_count);
    EXPECT_EQ(d.index_count, s.index_count);
    expect_indices_in_range(d);
    EXPECT_EQ(buffer_triangles(d), buffer_triangles(s));
    EXPECT_EQ(buffer_triangles(d), source_triangles(m, d.material));
    // Same vertices in the same fetch order: each dynamic vertex is the static
    // one split in two.
    for (uint32_t v = 0; v < d.vertex_count; ++v) {
      EXPECT_EQ(attribute3(d, v, "position"), attribute3(s, v, "position"));
      float n[3];
      std::memcpy(n, a.bytes.data() + size_t(v) * a.layout.stride, 12);
      EXPECT_EQ(glm::vec3(n[0], n[1], n[2]), attribute3(s, v, "normal"));
    }
    EXPECT_EQ(d.indices, s.indices);
    GeoBuffer back = decode_geobuffer(encode_geobuffer(d));
    EXPECT_TRUE(back.dynamic);
    EXPECT_EQ(back.streams[0].bytes, a.bytes);
  }
  o.attributes = {"position"};
  EXPECT_TRUE(build_dynamic(m, o)[0].streams.empty());
  EXPECT_EQ(encode_geobuffer(build_dynamic(m, o)[0]), encode_geobuffer(build_dynamic(m, o)[0]));
}

}  // namespace
}  // namespace kiln
