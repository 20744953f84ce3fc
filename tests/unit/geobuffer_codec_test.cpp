// The meshopt GeoBuffer codecs: exact round trips through whole packs with
// every codec, rejection of truncated and corrupted meshopt payloads, size
// against zstd alone, and the shared quad index chunk of assembled packs.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#define XXH_INLINE_ALL
#include <xxhash.h>
#include <nlohmann/json.hpp>

#include "formats/pack/geobuffer_codec.h"
#include "formats/pack/pack_chunks.h"
#include "formats/pack/pack_reader.h"
#include "formats/pack/pack_writer.h"
#include "packer/pack_builder.h"
#include "packer/pack_records.h"
#include "packer/program_static.h"
#include "support/memory_chunk_cache.h"
#include "support/pack_editing.h"

namespace kiln {
namespace {

using test::Bytes;
using test::entry;
using test::error_of;
using test::put_u32;
using test::put_u64;
using test::reseal_all;
using test::u32_at;
using test::u64_at;

const Codec kCodecs[] = {Codec::None, Codec::Zstd, Codec::MeshoptVertexIndex, Codec::MeshoptZstd};

// A (n + 1) x (n + 1) vertex grid with a smooth bump, per-corner analytic
// normals and UVs over [0, 1].
Mesh bumpy_grid(uint32_t n) {
  Mesh m;
  auto height = [](float x, float y) { return 0.6f * std::sin(0.31f * x) * std::cos(0.23f * y); };
  auto normal = [](float x, float y) {
    const float dx = 0.6f * 0.31f * std::cos(0.31f * x) * std::cos(0.23f * y);
    const float dy = -0.6f * 0.23f * std::sin(0.31f * x) * std::sin(0.23f * y);
    return glm::normalize(glm::vec3(-dx, -dy, 1.0f));
  };
  for (uint32_t y = 0; y <= n; ++y)
    for (uint32_t x = 0; x <= n; ++x)
      m.positions.push_back(glm::vec3(float(x), float(y), height(float(x), float(y))));
  for (uint32_t y = 0; y < n; ++y)
    for (uint32_t x = 0; x < n; ++x) {
      const uint32_t a = y * (n + 1) + x;
      const uint32_t v[4] = {a, a + 1, a + n + 2, a + n + 1};
      glm::vec3 nn[4];
      glm::vec2 uv[4];
      for (int k = 0; k < 4; ++k) {
        const glm::vec3& p = m.positions[v[k]];
        nn[k] = normal(p.x, p.y);
        uv[k] = glm::vec2(p.x, p.y) / float(n);
      }
      m.add_face({v[0], v[1], v[2], v[3]}, {nn[0], nn[1], nn[2], nn[3]},
                 {uv[0], uv[1], uv[2], uv[3]});
    }
  return m;
}

// GeoBuffers covering every section kind: triangles with own indices (static,
// float32 and quantised), lines (index sequence), a dynamic buffer with a stream, shared quads.
std::vector<GeoBuffer> sample_buffers() {
  std::vector<GeoBuffer> out;
  ProgramOptions f;
  f.attributes = {"position", "normal", "uv0"};
  use_float32_storage(f);
  out.push_back(build_static(bumpy_grid(20), f)[0]);
  ProgramOptions q;
  q.attributes = {"position", "normal", "tangent", "uv0", "uv1", "color0"};
  q.position = PositionStorage::unorm16;
  q.normal = NormalStorage::oct16;
  q.uv = UvStorage::float16;
  q.color = ColorStorage::unorm8;
  out.push_back(build_static(bumpy_grid(12), q)[0]);
  out.push_back(build_dynamic(bumpy_grid(12), ProgramOptions{})[0]);
  GeoBuffer lines = out[0];
  lines.program = "lines";
  lines.primitive = Primitive::Lines;
  out.push_back(lines);
  GeoBuffer quads;
  quads.program = "sprites";
  quads.layout.attributes = {{"center", VertexFormat::Float32x3, 0},
                             {"corner", VertexFormat::Float32x2, 12}};
  quads.layout.stride = 20;
  quads.vertex_count = 400;
  for (uint32_t v = 0; v < 400; ++v) {
    const float f[5] = {float(v / 4), 0.5f * float(v / 40), 1.0f, float(v % 2), float(v % 4 / 2)};
    const uint8_t* p = reinterpret_cast<const uint8_t*>(f);
    quads.vertices.insert(quads.vertices.end(), p, p + 20);
  }
  quads.index_source = IndexSource::SharedQuads;
  quads.index_count = 600;
  out.push_back(quads);
  return out;
}

Bytes streamed(const PackReader& r, size_t i) {
  Bytes out;
  ChunkStream s = r.stream(i);
  while (s.refill()) {
    out.insert(out.end(), s.cursor, s.end);
    s.cursor = s.end;
  }
  EXPECT_EQ(s.error(), "");
  return out;
}

TEST(GeoBufferCodec, EveryCodecDecodesToTheUncompressedChunkBytes) {
  const std::vector<GeoBuffer> buffers = sample_buffers();
  for (size_t b = 0; b < buffers.size(); ++b) {
    const Bytes raw = encode_geobuffer(buffers[b]);
    // The codec alone, whether or not the writer keeps its output.
    EXPECT_EQ(decode_geobuffer_meshopt(encode_geobuffer_meshopt(raw), raw.size()), raw) << b;
    for (Codec codec : kCodecs) {
      Bytes pack = build_pack({{"geo/x/0", ChunkKind::GeoBuffer, codec, raw}});
      PackReader r{std::span<const uint8_t>(pack)};
      if (codec != Codec::None) {
        EXPECT_NE(r.chunk(0).codec, Codec::None) << b;
      }
      EXPECT_EQ(r.chunk(0).decoded_size, raw.size());
      EXPECT_EQ(r.decode(0), raw) << "buffer " << b << " codec " << uint32_t(codec);
      EXPECT_EQ(streamed(r, 0), raw) << "buffer " << b << " codec " << uint32_t(codec);
      GeoBuffer back = decode_geobuffer(r.decode(0));
      EXPECT_EQ(back.vertices, buffers[b].vertices);
      EXPECT_EQ(back.indices, buffers[b].indices);
    }
  }
}

TEST(GeoBufferCodec, CachedEncodingsOfEveryCodecGiveTheSamePack) {
  for (const GeoBuffer& buffer : sample_buffers()) {
    const Bytes raw = encode_geobuffer(buffer);
    for (Codec codec : kCodecs) {
      const std::vector<PackChunkInput> chunks{{"geo/x/0", ChunkKind::GeoBuffer, codec, raw}};
      test::MemoryChunkCache cache;
      const Bytes uncached = build_pack(chunks);
      EXPECT_EQ(build_pack(chunks, &cache), uncached) << uint32_t(codec);
      EXPECT_EQ(build_pack(chunks, &cache), uncached) << uint32_t(codec);
      EXPECT_EQ(cache.hits, codec == Codec::None ? 0u : 1u) << uint32_t(codec);
    }
  }
}

TEST(GeoBufferCodec, StaticTrianglesUseTheIndexBufferCodec) {
  const Bytes raw = encode_geobuffer(build_static(bumpy_grid(20))[0]);
  const Bytes enc = encode_geobuffer_meshopt(raw);
  const GeoChunkLayout l = parse_geobuffer_layout(raw);
  const size_t table = size_t(l.descriptor_end);
  EXPECT_EQ(enc[table], 1);      // vertices: vertex codec
  EXPECT_EQ(enc[table + 8], 2);  // indices: index buffer codec
}

TEST(GeoBufferCodec, RejectsTruncatedMeshoptPayloads) {
  const Bytes raw = encode_geobuffer(sample_buffers()[2]);
  const Bytes enc = encode_geobuffer_meshopt(raw);
  for (size_t len = 0; len < enc.size(); len += (len < 400 ? 1 : 37))
    EXPECT_THROW(decode_geobuffer_meshopt(std::span<const uint8_t>(enc.data(), len), raw.size()),
                 PackError)
        << len;
  Bytes longer = enc;
  longer.push_back(0);
  EXPECT_NE(error_of([&] { decode_geobuffer_meshopt(longer, raw.size()); }).find("add up to"),
            std::string::npos);
  EXPECT_NE(error_of([&] { decode_geobuffer_meshopt(enc, raw.size() + 64); }).find("implies"),
            std::string::npos);

  // In a pack: the stored size shrunk by a few bytes, every checksum resealed.
  for (Codec codec : {Codec::MeshoptVertexIndex, Codec::MeshoptZstd}) {
    Bytes pack = build_pack({{"geo/dyn/0", ChunkKind::GeoBuffer, codec, raw}});
    ASSERT_EQ(PackReader{std::span<const uint8_t>(pack)}.chunk(0).codec, codec);
    put_u64(pack, entry(0) + 80, u64_at(pack, entry(0) + 80) - 5);
    reseal_all(pack);
    PackReader r{std::span<const uint8_t>(pack)};
    const std::string e = error_of([&] { r.decode(0); });
    EXPECT_EQ(e.find("chunk 0 'geo/dyn/0': "), 0u) << e;
    ChunkStream s = r.stream(0);
    EXPECT_FALSE(s.refill());
    EXPECT_NE(s.error(), "");
  }
}

TEST(GeoBufferCodec, RejectsCorruptedMeshoptPayloads) {
  const Bytes raw = encode_geobuffer(sample_buffers()[2]);
  const Bytes enc = encode_geobuffer_meshopt(raw);
  const GeoChunkLayout l = parse_geobuffer_layout(raw);
  const size_t table = size_t(l.descriptor_end);
  const size_t data = table + 8 * l.sections.size();
  auto rejected = [&](std::function<void(Bytes&)> edit, const std::string& why) {
    Bytes b = enc;
    edit(b);
    const std::string e = error_of([&] { decode_geobuffer_meshopt(b, raw.size()); });
    EXPECT_NE(e.find(why), std::string::npos) << "wanted '" << why << "', got '" << e << "'";
  };
  rejected([&](Bytes& b) { b[data] ^= 0xff; }, "vertex section: vertex codec error");
  const uint32_t vsize = u32_at(enc, table + 4);
  rejected([&](Bytes& b) { b[data + vsize] ^= 0xff; }, "index section: index codec error");
  rejected([&](Bytes& b) { put_u32(b, table, 7); }, "vertex section: unknown or wrong method 7");
  rejected([&](Bytes& b) { put_u32(b, table + 8, 1); }, "index section: unknown or wrong method");
  rejected([&](Bytes& b) { put_u32(b, table + 4, vsize + 1); }, "add up to");
  rejected([&](Bytes& b) { put_u32(b, 48, 1u << 30); }, "implies");  // vertex count
  rejected([&](Bytes& b) { put_u32(b, 128, 99); }, "unknown semantic 99");
  // A tiny vertex payload claiming the whole section is refused before allocating.
  rejected(
      [&](Bytes& b) {
        put_u32(b, table + 4, 1);
        b.resize(data + 1 + (b.size() - data - vsize));
      },
      "cannot hold");

  // Random damage anywhere: an error or bytes of the right size, never more.
  std::mt19937 rng(5);
  for (int trial = 0; trial < 300; ++trial) {
    Bytes b = enc;
    b[rng() % b.size()] ^= uint8_t(1 + rng() % 255);
    try {
      EXPECT_EQ(decode_geobuffer_meshopt(b, raw.size()).size(), raw.size());
    } catch (const PackError&) {
    }
  }

  // Through a pack, resealed: the error names the chunk.
  Bytes pack = build_pack({{"meta", ChunkKind::Meta, Codec::None, {'{', '}'}},
                           {"geo/dyn/0", ChunkKind::GeoBuffer, Codec::MeshoptVertexIndex, raw}});
  pack[size_t(u64_at(pack, entry(1) + 72)) + data] ^= 0xff;
  EXPECT_THROW(PackReader{std::span<const uint8_t>(pack)}.decode(1), PackError);  // checksum
  reseal_all(pack);
  const std::string e = error_of([&] { PackReader{std::span<const uint8_t>(pack)}.decode(1); });
  EXPECT_NE(e.find("chunk 1 'geo/dyn/0': meshopt: vertex section"), std::string::npos) << e;
  // Meshopt codecs are refused on chunks that are not GeoBuffers.
  put_u32(pack, entry(0) + 68, 2);
  reseal_all(pack);
  EXPECT_NE(error_of([&] { PackReader{std::span<const uint8_t>(pack)}; }).find("not a GeoBuffer"),
            std::string::npos);
  EXPECT_THROW(build_pack({{"meta", ChunkKind::Meta, Codec::MeshoptZstd, {'{', '}'}}}), PackError);
}

TEST(GeoBufferCodec, MeshoptMakesABumpyGridSmallerThanZstdAlone) {
  const GeoBuffer g = build_static(bumpy_grid(315))[0];  // 316 x 316 vertices
  ASSERT_EQ(g.vertex_count, 316u * 316u);
  const Bytes raw = encode_geobuffer(g);
  auto stored = [&](Codec codec) {
    Bytes pack = build_pack({{"geo/grid/0", ChunkKind::GeoBuffer, codec, raw}});
    PackReader r{std::span<const uint8_t>(pack)};
    EXPECT_EQ(r.chunk(0).codec, codec);
    EXPECT_EQ(r.decode(0), raw);
    return r.chunk(0).stored_size;
  };
  const uint64_t zstd = stored(Codec::Zstd);
  const uint64_t meshopt_zstd = stored(Codec::MeshoptZstd);
  std::cout << "raw " << raw.size() << ", zstd " << zstd << ", meshopt+zstd " << meshopt_zstd
            << "\n";
  EXPECT_LT(meshopt_zstd, zstd);
}

TEST(PackBuilder, SharedQuadIndicesAreOneChunkSizedForTheLargestBuffer) {
  std::vector<GeoBuffer> buffers = sample_buffers();
  GeoBuffer quads = buffers.back();
  GeoBuffer big = quads;
  big.vertex_count = 4 * 16384;  // 65536 vertices: 16-bit indices still fit
  big.index_count = 6 * 16384;
  big.vertices.assign(size_t(big.vertex_count) * 20, 0);
  PackMeshExport a{"a", "sprites", {quads, big}, {nullptr, nullptr}, GeoCompression::meshopt};
  PackMeshExport b{"b", "static", {buffers[0]}, {nullptr}, GeoCompression::meshopt_zstd};
  const std::vector<PackChunkInput> chunks = assemble_pack("p", {a, b}, {});
  const PackChunkInput* shared = nullptr;
  for (const PackChunkInput& c : chunks)
    if (c.name == "geo/quads") shared = &c;
  ASSERT_NE(shared, nullptr);
  EXPECT_EQ(shared->kind, ChunkKind::QuadIndices);
  QuadIndexChunk q = parse_quad_index_chunk(shared->data);
  EXPECT_EQ(q.quad_count, 16384u);
  EXPECT_EQ(q.index_size, 2u);
  const nlohmann::json meta = nlohmann::json::parse(chunks[0].data.begin(), chunks[0].data.end());
  EXPECT_EQ(meta["quad_indices"], "geo/quads");
  EXPECT_EQ(chunks[1].codec, Codec::MeshoptVertexIndex);
  EXPECT_EQ(chunks[3].codec, Codec::MeshoptZstd);

  big.vertex_count += 4;
  big.index_count += 6;
  big.vertices.resize(size_t(big.vertex_count) * 20);
  a.geobuffers = {big};
  for (const PackChunkInput& c : assemble_pack("p", {a}, {}))
    if (c.name == "geo/quads") {
      EXPECT_EQ(parse_quad_index_chunk(c.data).index_size, 4u);
    }
  // No shared-quad buffer, no chunk and no meta field.
  const std::vector<PackChunkInput> plain = assemble_pack("p", {b}, {});
  for (const PackChunkInput& c : plain) EXPECT_NE(c.name, "geo/quads");
  EXPECT_FALSE(
      nlohmann::json::parse(plain[0].data.begin(), plain[0].data.end()).contains("quad_indices"));
  // The same project gives the same bytes.
  EXPECT_EQ(build_pack(assemble_pack("p", {a, b}, {})), build_pack(assemble_pack("p", {a, b}, {})));
  Bytes pack = build_pack(assemble_pack("p", {a, b}, {}));
  PackReader r{std::span<const uint8_t>(pack)};
  for (size_t i = 0; i < r.chunk_count(); ++i) EXPECT_NO_THROW(r.decode(i)) << i;
}

}  // namespace
}  // namespace kiln
