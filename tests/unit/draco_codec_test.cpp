// The Draco GeoBuffer codec: spheres with float and quantised layouts decode
// to valid chunks with the same triangles within the quantisation bound,
// smaller than meshopt_zstd, the same bytes every time; truncated and
// corrupted Draco payloads are PackErrors; GeoBuffers Draco cannot take are refused.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <functional>
#include <iostream>
#include <stdexcept>
#include <string>
#include <vector>

#define XXH_INLINE_ALL
#include <xxhash.h>

#include "baker/mesh/primitives.h"
#include "formats/pack/draco_codec.h"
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
using test::put_u64;
using test::reseal_all;
using test::u64_at;

ProgramOptions float_layout() {
  ProgramOptions o;
  o.attributes = {"position", "normal", "uv0"};
  use_float32_storage(o);
  return o;
}

ProgramOptions quantised_layout() {
  ProgramOptions o;
  o.attributes = {"position", "normal", "tangent", "uv0", "color0"};
  o.position = PositionStorage::unorm16;
  o.normal = NormalStorage::oct16;
  o.uv = UvStorage::float16;
  o.color = ColorStorage::unorm8;
  return o;
}

GeoBuffer sphere(const ProgramOptions& o) {
  return build_static(make_sphere(1.5f, 48, 24), o)[0];
}

Bytes pack_of(const Bytes& chunk, Codec codec) {
  return build_pack({{"geo", ChunkKind::GeoBuffer, codec, chunk}});
}

// Triangle centroids as a GPU decodes the positions.
std::vector<glm::vec3> centroids(const GeoBuffer& g) {
  std::vector<glm::vec3> out;
  const VertexAttribute* pos = g.layout.find("position");
  auto position = [&](uint32_t v) {
    const uint8_t* p = g.vertices.data() + size_t(v) * g.layout.stride + pos->offset;
    glm::vec3 x;
    if (pos->format == VertexFormat::Float32x3) {
      std::memcpy(&x, p, 12);
    } else {
      uint16_t q[3];
      std::memcpy(q, p, 6);
      for (int c = 0; c < 3; ++c)
        x[c] = g.position_decode.offset[c] + g.position_decode.scale[c] * (float(q[c]) / 65535.0f);
    }
    return x;
  };
  auto index = [&](uint32_t i) {
    uint32_t v = 0;
    std::memcpy(&v, g.indices.data() + size_t(i) * g.index_size, g.index_size);
    return v;
  };
  for (uint32_t t = 0; t + 2 < g.index_count; t += 3)
    out.push_back((position(index(t)) + position(index(t + 1)) + position(index(t + 2))) / 3.0f);
  return out;
}

// The largest distance from a centroid of `a` to the nearest centroid of `b`.
float farthest_nearest(const std::vector<glm::vec3>& a, const std::vector<glm::vec3>& b) {
  float worst = 0.0f;
  for (const glm::vec3& x : a) {
    float best = INFINITY;
    for (const glm::vec3& y : b) best = std::min(best, glm::length(x - y));
    worst = std::max(worst, best);
  }
  return worst;
}

TEST(DracoCodec, SpheresDecodeToValidChunksWithTheSameTriangles) {
  for (const ProgramOptions& o : {float_layout(), quantised_layout()}) {
    const GeoBuffer g = sphere(o);
    const Bytes raw = encode_geobuffer(g);
    const Bytes pack = pack_of(raw, Codec::Draco);
    PackReader r(pack);
    ASSERT_EQ(r.chunk(0).codec, Codec::Draco);
    const Bytes decoded = r.decode(0);
    ASSERT_EQ(decoded.size(), r.chunk(0).decoded_size);
    const GeoBufferChunk c = parse_geobuffer_chunk(decoded);
    EXPECT_EQ(c.index_count, g.index_count);
    EXPECT_EQ(c.program, "static");
    EXPECT_EQ(c.stride, g.layout.stride);
    ASSERT_EQ(c.attributes.size(), g.layout.attributes.size());

    const GeoBuffer back = decode_geobuffer(decoded);
    // Float positions: 16 bits over the 3-unit extent; unorm16 ones are kept exactly.
    const float bound = o.position == PositionStorage::float32 ? 3.0f / 65535.0f : 1e-5f;
    const std::vector<glm::vec3> before = centroids(g), after = centroids(back);
    EXPECT_LE(farthest_nearest(after, before), bound);
    EXPECT_LE(farthest_nearest(before, after), bound);
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(back.bounds_min[k], g.bounds_min[k], bound);
      EXPECT_NEAR(back.bounds_max[k], g.bounds_max[k], bound);
    }

    // A sphere's smooth normals point away from its centre.
    if (o.normal == NormalStorage::float32) {
      const VertexAttribute* n = back.layout.find("normal");
      const VertexAttribute* p = back.layout.find("position");
      for (uint32_t v = 0; v < back.vertex_count; ++v) {
        glm::vec3 nv, pv;
        std::memcpy(&nv, back.vertices.data() + size_t(v) * back.layout.stride + n->offset, 12);
        std::memcpy(&pv, back.vertices.data() + size_t(v) * back.layout.stride + p->offset, 12);
        ASSERT_NEAR(glm::length(nv), 1.0f, 1e-3f);
        ASSERT_GT(glm::dot(nv, glm::normalize(pv)), 0.999f) << v;
      }
    }
  }
}

TEST(DracoCodec, SmallerThanMeshoptZstdAndTheSameBytesTwice) {
  for (const ProgramOptions& o : {float_layout(), quantised_layout()}) {
    const Bytes raw = encode_geobuffer(sphere(o));
    auto stored = [&](Codec codec) { return PackReader(pack_of(raw, codec)).chunk(0).stored_size; };
    const uint64_t draco = stored(Codec::Draco), meshopt_zstd = stored(Codec::MeshoptZstd);
    std::cout << (o.position == PositionStorage::float32 ? "float32" : "quantised")
              << " sphere: " << raw.size() << " bytes raw, zstd " << stored(Codec::Zstd)
              << ", meshopt_zstd " << meshopt_zstd << ", draco " << draco << "\n";
    EXPECT_LT(draco, meshopt_zstd);
    EXPECT_EQ(pack_of(raw, Codec::Draco), pack_of(raw, Codec::Draco));
    const DracoEncoded a = encode_geobuffer_draco(raw), b = encode_geobuffer_draco(raw);
    EXPECT_EQ(a.stored, b.stored);
    EXPECT_EQ(a.decoded, b.decoded);
    // Decoding the decoded chunk again through Draco gives it back unchanged in size and layout.
    EXPECT_EQ(decode_geobuffer_draco(a.stored, a.decoded.size()), a.decoded);
  }
}

TEST(DracoCodec, CachedEncodingKeepsTheDecodedSize) {
  const Bytes raw = encode_geobuffer(sphere(quantised_layout()));
  const std::vector<PackChunkInput> chunks{{"geo", ChunkKind::GeoBuffer, Codec::Draco, raw}};
  test::MemoryChunkCache cache;
  const Bytes uncached = build_pack(chunks);
  EXPECT_EQ(build_pack(chunks, &cache), uncached);
  const Bytes cached = build_pack(chunks, &cache);
  EXPECT_EQ(cache.hits, 1u);
  EXPECT_EQ(cached, uncached);
  // Draco's decoded chunk is not the input, and the TOC must say its size.
  EXPECT_EQ(PackReader(cached).chunk(0).decoded_size, encode_geobuffer_draco(raw).decoded.size());
}

TEST(DracoCodec, ExtraStreamsAreStoredAsTheyAre) {
  GeoBuffer g = sphere(float_layout());
  GeoStream s;
  s.name = "extra";
  s.layout.attributes = {{"plane", VertexFormat::Float32x4, 0}};
  s.layout.stride = 16;
  s.count = 37;
  for (uint32_t i = 0; i < s.count * s.layout.stride; ++i) s.bytes.push_back(uint8_t(i * 7 + 3));
  g.streams.push_back(s);
  const Bytes pack = pack_of(encode_geobuffer(g), Codec::Draco);
  PackReader r(pack);
  ASSERT_EQ(r.chunk(0).codec, Codec::Draco);
  const GeoBuffer back = decode_geobuffer(r.decode(0));
  ASSERT_EQ(back.streams.size(), 1u);
  EXPECT_EQ(back.streams[0].name, "extra");
  EXPECT_EQ(back.streams[0].bytes, s.bytes);
  EXPECT_EQ(back.index_count, g.index_count);
}

TEST(DracoCodec, RejectsTruncatedAndCorruptedPayloads) {
  const Bytes raw = encode_geobuffer(sphere(quantised_layout()));
  const DracoEncoded d = encode_geobuffer_draco(raw);
  const size_t descriptors = parse_geobuffer_layout(d.decoded).descriptor_end;
  const size_t blob = d.stored.size() - descriptors;

  // Truncated stored bytes, directly and through a pack whose TOC was shortened.
  for (size_t keep : {size_t(0), size_t(100), descriptors, descriptors + 1, descriptors + 10,
                      descriptors + blob / 2, d.stored.size() - 1}) {
    const std::span<const uint8_t> cut(d.stored.data(), keep);
    EXPECT_NE(error_of([&] { decode_geobuffer_draco(cut, d.decoded.size()); }), "(no PackError)")
        << keep;
  }
  Bytes pack = pack_of(raw, Codec::Draco);
  const uint64_t offset = u64_at(pack, entry(0) + 72), size = u64_at(pack, entry(0) + 80);
  for (uint64_t keep : {size - 1, size - 17, size / 2, uint64_t(descriptors + 3)}) {
    Bytes b = pack;
    put_u64(b, entry(0) + 80, keep);
    reseal_all(b);
    PackReader r(b);
    const std::string e = error_of([&] { r.decode(0); });
    EXPECT_NE(e.find("chunk 0 'geo': draco: "), std::string::npos) << keep << ": " << e;
  }

  // A decoded size the header does not imply.
  EXPECT_NE(
      error_of([&] { decode_geobuffer_draco(d.stored, d.decoded.size() + 64); }).find("implies"),
      std::string::npos);

  // Corrupted bytes anywhere in the Draco blob: a PackError or a valid chunk
  // of the TOC's size, never a crash (run under the sanitizers in CI).
  size_t errors = 0, tried = 0;
  for (uint64_t at = offset + descriptors; at < offset + size; at += 3) {
    for (uint8_t flip : {uint8_t(0xff), uint8_t(0x10)}) {
      Bytes b = pack;
      b[at] ^= flip;
      reseal_all(b);
      PackReader r(b);
      ++tried;
      try {
        const Bytes out = r.decode(0);
        EXPECT_EQ(out.size(), r.chunk(0).decoded_size);
        parse_geobuffer_chunk(out);
      } catch (const PackError& e) {
        ++errors;
        EXPECT_EQ(std::string(e.what()).rfind("chunk 0 'geo': ", 0), 0u) << e.what();
      }
    }
  }
  std::cout << errors << " of " << tried << " corruptions rejected\n";
  EXPECT_GT(errors, tried / 4);
}

TEST(DracoCodec, RefusesGeoBuffersItCannotTake) {
  GeoBuffer lines = sphere(float_layout());
  lines.program = "lines";
  lines.primitive = Primitive::Lines;
  GeoBuffer quads;
  quads.program = "sprites";
  quads.layout.attributes = {{"center", VertexFormat::Float32x3, 0},
                             {"corner", VertexFormat::Float32x2, 12}};
  quads.layout.stride = 20;
  quads.vertex_count = 4;
  quads.vertices.assign(80, 0);
  quads.index_source = IndexSource::SharedQuads;
  quads.index_count = 6;
  GeoBuffer nopos = sphere(float_layout());
  nopos.program = "weird";
  nopos.layout.attributes[0].semantic = "uv1";
  GeoBuffer dynamic = build_dynamic(make_sphere(1.0f, 8, 4), ProgramOptions{})[0];

  const std::pair<GeoBuffer, const char*> cases[] = {
      {lines, "triangles only"},
      {quads, "shared quad indices"},
      {nopos, "position"},
      {dynamic, "dynamic"},
  };
  for (const auto& c : cases) {
    // Named, not a structured binding: clang 14 cannot capture those in a lambda.
    const GeoBuffer& g = c.first;
    const char* why = c.second;
    PackMeshExport e;
    e.name = "thing";
    e.program = g.program;
    e.geobuffers = {g};
    e.compression = GeoCompression::draco;
    std::string message = "(no error)";
    try {
      assemble_pack("p", {e}, {});
    } catch (const std::runtime_error& x) {
      message = x.what();
    }
    EXPECT_NE(message.find("export 'thing': program '" + g.program + "'"), std::string::npos)
        << message;
    EXPECT_NE(message.find(why), std::string::npos) << message;
    // The writer refuses them too.
    EXPECT_NE(error_of([&] { pack_of(encode_geobuffer(g), Codec::Draco); }).find("draco: "),
              std::string::npos);
  }
  EXPECT_NE(error_of([&] {
              build_pack({{"meta", ChunkKind::Meta, Codec::Draco, {'{', '}'}}});
            }).find("GeoBuffer chunks only"),
            std::string::npos);
  EXPECT_EQ(geo_codec(GeoCompression::draco), Codec::Draco);
}

}  // namespace
}  // namespace kiln
