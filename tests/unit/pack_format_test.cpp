// The `.kpack` container: writer/reader round trips, determinism, rejection of
// every class of corruption, zero-copy views, and the GeoBuffer and Texture
// chunk records.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <functional>
#include <random>
#include <string>
#include <vector>

#define XXH_INLINE_ALL
#include <xxhash.h>

#include "formats/pack/geobuffer_codec.h"
#include "formats/pack/pack_chunks.h"
#include "formats/pack/pack_reader.h"
#include "formats/pack/pack_writer.h"
#include "packer/pack_records.h"
#include "support/memory_chunk_cache.h"
#include "support/pack_editing.h"

namespace kiln {
namespace {

using test::Bytes;
using test::entry;
using test::error_of;
using test::put_u32;
using test::put_u64;
using test::reseal;
using test::u64_at;

Bytes text_bytes(const std::string& s) {
  return Bytes(s.begin(), s.end());
}

Bytes random_bytes(size_t n, uint32_t seed) {
  std::mt19937 rng(seed);
  Bytes b(n);
  for (uint8_t& v : b) v = uint8_t(rng());
  return b;
}

Bytes repetitive_bytes(size_t n) {
  Bytes b(n);
  for (size_t i = 0; i < n; ++i) b[i] = uint8_t((i / 7) % 13);
  return b;
}

// Chunks 0..4: compressible JSON, incompressible noise, empty, a large
// compressible block (several stream refills), a chunk asked to stay raw.
std::vector<PackChunkInput> sample_chunks() {
  std::string json = "{\"kiln_pack\":1,\"name\":\"demo\",\"exports\":[";
  for (int i = 0; i < 40; ++i) json += "{\"name\":\"ball\",\"program\":\"static\"},";
  json += "{}]}";
  return {
      {"meta", ChunkKind::Meta, Codec::Zstd, text_bytes(json)},
      {"tex/noise", ChunkKind::Texture, Codec::Zstd, random_bytes(5000, 7)},
      {"geo/empty/0", ChunkKind::GeoBuffer, Codec::Zstd, {}},
      {"geo/big/0", ChunkKind::GeoBuffer, Codec::Zstd, repetitive_bytes(300000)},
      {"geo/raw/0", ChunkKind::GeoBuffer, Codec::None, repetitive_bytes(1000)},
  };
}

// Expects constructing a reader over `b` to throw a PackError containing `what`.
void expect_rejected(const Bytes& b, const std::string& what) {
  try {
    PackReader r{std::span<const uint8_t>(b)};
    FAIL() << "accepted; expected an error containing '" << what << "'";
  } catch (const PackError& e) {
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

TEST(PackFormat, RoundTrip) {
  std::vector<PackChunkInput> chunks = sample_chunks();
  Bytes pack = build_pack(chunks);
  ASSERT_EQ(pack.size() % kPackAlignment, 0u);
  EXPECT_EQ(std::memcmp(pack.data(), "KILNPACK", 8), 0);

  PackReader r{std::span<const uint8_t>(pack)};
  ASSERT_EQ(r.chunk_count(), chunks.size());
  for (size_t i = 0; i < chunks.size(); ++i) {
    const ChunkInfo& c = r.chunk(i);
    EXPECT_EQ(c.name, chunks[i].name);
    EXPECT_EQ(c.kind, chunks[i].kind);
    EXPECT_EQ(c.decoded_size, chunks[i].data.size());
    EXPECT_EQ(c.offset % kPackAlignment, 0u);
    EXPECT_NO_THROW(r.verify(i));
    EXPECT_EQ(r.decode(i), chunks[i].data) << c.name;
    EXPECT_EQ(r.find(c.name), i);
  }
  EXPECT_EQ(r.chunk(0).codec, Codec::Zstd);  // JSON compresses
  EXPECT_LT(r.chunk(0).stored_size, r.chunk(0).decoded_size);
  EXPECT_EQ(r.chunk(1).codec, Codec::None);  // noise does not
  EXPECT_EQ(r.chunk(2).codec, Codec::None);  // empty
  EXPECT_EQ(r.chunk(2).stored_size, 0u);
  EXPECT_EQ(r.chunk(3).codec, Codec::Zstd);
  EXPECT_EQ(r.chunk(4).codec, Codec::None);  // asked for
  EXPECT_FALSE(r.find("nope").has_value());
  EXPECT_THROW(r.chunk(5), PackError);
}

TEST(PackFormat, EmptyPack) {
  Bytes pack = build_pack({});
  EXPECT_EQ(pack.size(), kPackHeaderSize);
  PackReader r{std::span<const uint8_t>(pack)};
  EXPECT_EQ(r.chunk_count(), 0u);
}

TEST(PackFormat, PaddingIsZero) {
  Bytes pack = build_pack(sample_chunks());
  PackReader r{std::span<const uint8_t>(pack)};
  std::vector<bool> used(pack.size(), false);
  for (size_t i = 0; i < kPackHeaderSize + r.chunk_count() * kPackTocEntrySize; ++i) used[i] = true;
  for (size_t i = 0; i < r.chunk_count(); ++i)
    for (uint64_t k = 0; k < r.chunk(i).stored_size; ++k) used[r.chunk(i).offset + k] = true;
  for (size_t i = 0; i < pack.size(); ++i)
    if (!used[i]) {
      ASSERT_EQ(pack[i], 0) << "byte " << i;
    }
}

TEST(PackFormat, Deterministic) {
  Bytes a = build_pack(sample_chunks());
  Bytes b = build_pack(sample_chunks());
  EXPECT_EQ(a, b);
}

TEST(PackFormat, CachedEncodingsGiveTheSameBytesWithoutEncodingAgain) {
  test::MemoryChunkCache cache;
  const Bytes uncached = build_pack(sample_chunks());
  EXPECT_EQ(build_pack(sample_chunks(), &cache), uncached);
  // Every chunk with bytes and a codec was offered, the empty and raw ones not.
  EXPECT_EQ(cache.puts, 3u);
  EXPECT_EQ(cache.hits, 0u);
  PackBuildStats stats;
  EXPECT_EQ(build_pack(sample_chunks(), &cache, &stats), uncached);
  EXPECT_EQ(cache.puts, 3u);
  EXPECT_EQ(cache.hits, 3u);
  EXPECT_EQ(stats.chunks_cached, 3u);
  EXPECT_EQ(stats.chunks_encoded, 0u);
  EXPECT_EQ(stats.encode_ms, 0.0);
}

TEST(PackFormat, IdenticalChunksAreEncodedOnce) {
  const Bytes big = repetitive_bytes(300000);
  const std::vector<PackChunkInput> chunks{
      {"tex/a-srgb", ChunkKind::Texture, Codec::Zstd, big},
      {"tex/a-linear", ChunkKind::Texture, Codec::Zstd, big},
      {"other", ChunkKind::Meta, Codec::Zstd, text_bytes("{}")}};
  PackBuildStats stats;
  const Bytes pack = build_pack(chunks, nullptr, &stats);
  EXPECT_EQ(stats.chunks_encoded, 2u);
  EXPECT_EQ(stats.chunks_cached, 1u);
  PackReader r{std::span<const uint8_t>(pack)};
  EXPECT_EQ(r.decode(0), big);
  EXPECT_EQ(r.decode(1), big);
  EXPECT_EQ(r.chunk(0).stored_size, r.chunk(1).stored_size);
}

TEST(PackFormat, EncodingKeysDependOnCodecAndBytesNotOnName) {
  const PackChunkInput a{"a", ChunkKind::Meta, Codec::Zstd, text_bytes("{\"x\":1}")};
  PackChunkInput renamed = a;
  renamed.name = "b";
  // The kind counts only through the zstd settings of the level, which at
  // Max are the same for every kind.
  PackChunkInput other_kind = renamed;
  other_kind.kind = ChunkKind::Texture;
  EXPECT_EQ(chunk_encoding_key(a, PackLevel::Max), chunk_encoding_key(other_kind, PackLevel::Max));
  PackChunkInput other_codec = a;
  other_codec.codec = Codec::None;
  PackChunkInput other_bytes = a;
  other_bytes.data.back() ^= 1;
  EXPECT_EQ(chunk_encoding_key(a), chunk_encoding_key(renamed));
  EXPECT_FALSE(chunk_encoding_key(a) == chunk_encoding_key(other_codec));
  EXPECT_FALSE(chunk_encoding_key(a) == chunk_encoding_key(other_bytes));
}

TEST(PackFormat, CachedEncodingsThatDoNotFitTheChunkAreIgnored) {
  test::MemoryChunkCache cache;
  const Bytes uncached = build_pack(sample_chunks());
  build_pack(sample_chunks(), &cache);
  ASSERT_EQ(cache.entries.size(), 3u);
  // Entries that cannot be an encoding of their chunk: too short, a codec the
  // chunk did not ask for, a wrong decoded size, bytes no smaller than the chunk.
  std::vector<std::function<void(Bytes&)>> damage = {
      [](Bytes& b) { b.resize(5); },
      [](Bytes& b) { put_u32(b, 0, uint32_t(Codec::Draco)); },
      [](Bytes& b) { put_u64(b, 4, u64_at(b, 4) + 1); },
      [](Bytes& b) { b.resize(b.size() + 400000, 0); },
  };
  for (size_t d = 0; d < damage.size(); ++d) {
    test::MemoryChunkCache bad;
    bad.entries = cache.entries;
    for (auto& [key, bytes] : bad.entries) damage[d](bytes);
    EXPECT_EQ(build_pack(sample_chunks(), &bad), uncached) << "damage " << d;
    EXPECT_EQ(bad.puts, 3u) << "damage " << d;  // encoded afresh and offered again
  }
}

TEST(PackFormat, WriterRejectsBadInput) {
  auto build = [](std::vector<PackChunkInput> c) { return [c] { build_pack(c); }; };
  EXPECT_NE(error_of(build({{"a", ChunkKind::Meta, Codec::Zstd, {}},
                            {"a", ChunkKind::Meta, Codec::Zstd, {}}}))
                .find("chunk 1 'a': duplicate name"),
            std::string::npos);
  EXPECT_NE(error_of(build({{"", ChunkKind::Meta, Codec::Zstd, {}}})).find("empty name"),
            std::string::npos);
  EXPECT_NE(error_of(build({{std::string(64, 'x'), ChunkKind::Meta, Codec::Zstd, {}}}))
                .find("at most 63"),
            std::string::npos);
  EXPECT_NO_THROW(build_pack({{std::string(63, 'x'), ChunkKind::Meta, Codec::Zstd, {}}}));
  EXPECT_NE(error_of(build({{"k", ChunkKind(9), Codec::Zstd, {}}})).find("unknown kind"),
            std::string::npos);
}

TEST(PackFormat, OpenMapsAndViewIsZeroCopy) {
  std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("kiln_pack_test_" + std::to_string(::getpid()));
  std::filesystem::path path = dir / "sample.kpack";
  std::vector<PackChunkInput> chunks = sample_chunks();
  write_pack(path, chunks);
  {
    PackReader r = PackReader::open(path);
    std::span<const uint8_t> all = r.bytes();
    ASSERT_EQ(all.size(), std::filesystem::file_size(path));
    std::span<const uint8_t> v = r.view(4);
    EXPECT_EQ(v.data(), all.data() + r.chunk(4).offset);  // a pointer into the mapping
    EXPECT_EQ(Bytes(v.begin(), v.end()), chunks[4].data);
    EXPECT_EQ(r.view(2).size(), 0u);
    EXPECT_EQ(r.decode(3), chunks[3].data);
    std::string why = error_of([&] { r.view(0); });
    EXPECT_NE(why.find("chunk 0 'meta': view() needs an uncompressed chunk"), std::string::npos)
        << why;
    EXPECT_EQ(why.rfind(path.string(), 0), 0u) << "messages start with the path: " << why;

    PackReader moved = std::move(r);  // the mapping moves with the reader
    EXPECT_EQ(moved.view(4).data(), v.data());
  }
  std::string why = error_of([&] { PackReader::open(dir / "missing.kpack"); });
  EXPECT_NE(why.find("cannot open"), std::string::npos) << why;
  std::filesystem::remove_all(dir);
}

TEST(PackFormat, ViewOfCallerBytesIsZeroCopy) {
  Bytes pack = build_pack(sample_chunks());
  PackReader r{std::span<const uint8_t>(pack)};
  EXPECT_EQ(r.view(1).data(), pack.data() + r.chunk(1).offset);
}

TEST(PackFormat, StreamRefillsInPieces) {
  std::vector<PackChunkInput> chunks = sample_chunks();
  Bytes pack = build_pack(chunks);
  PackReader r{std::span<const uint8_t>(pack)};
  ChunkStream s = r.stream(3);
  Bytes got;
  int refills = 0;
  while (s.refill()) {
    ++refills;
    got.insert(got.end(), s.cursor, s.end);
    s.cursor = s.end;
  }
  EXPECT_TRUE(s.error().empty()) << s.error();
  EXPECT_GT(refills, 1);
  EXPECT_EQ(got, chunks[3].data);
  EXPECT_FALSE(s.refill());  // stays at the end
}

TEST(PackFormat, RejectsBadMagic) {
  Bytes pack = build_pack(sample_chunks());
  pack[0] = 'X';
  expect_rejected(pack, "bad magic");
}

TEST(PackFormat, RejectsBadVersion) {
  Bytes pack = build_pack(sample_chunks());
  put_u32(pack, 8, 2);
  expect_rejected(pack, "unsupported version 2");
}

TEST(PackFormat, RejectsHeaderDamage) {
  Bytes pack = build_pack(sample_chunks());
  Bytes a = pack;
  a[12] ^= 1;  // flags, not resealed
  expect_rejected(a, "header checksum mismatch");
  reseal(a);
  expect_rejected(a, "unknown header flags");
  Bytes b = pack;
  b[entry(0) + 70] ^= 1;  // inside the TOC, not resealed
  expect_rejected(b, "table of contents checksum mismatch");
  Bytes c = pack;
  put_u64(c, 24, pack.size());  // TOC offset at the end: no room for its entries
  reseal(c);
  expect_rejected(c, "runs past the end of the file");
}

TEST(PackFormat, RejectsTruncatedFiles) {
  Bytes pack = build_pack(sample_chunks());
  for (size_t len : {size_t(0), size_t(1), size_t(8), size_t(63), size_t(64), size_t(100),
                     entry(5) - 1, pack.size() / 2, pack.size() - 1}) {
    Bytes cut(pack.begin(), pack.begin() + len);
    expect_rejected(cut, "truncated");
  }
  Bytes longer = pack;
  longer.push_back(0);
  expect_rejected(longer, "trailing bytes");
}

TEST(PackFormat, RejectsTocEntryOutOfBounds) {
  Bytes pack = build_pack(sample_chunks());
  Bytes a = pack;
  put_u64(a, entry(1) + 80, pack.size());  // stored size
  put_u64(a, entry(1) + 88, pack.size());  // decoded size, to stay consistent for Codec::None
  reseal(a);
  expect_rejected(a, "chunk 1 'tex/noise': stored bytes");
  Bytes b = pack;
  put_u64(b, entry(4) + 72, uint64_t(1) << 63);  // offset far outside (and overflow bait)
  reseal(b);
  expect_rejected(b, "chunk 4 'geo/raw/0': stored bytes");
  Bytes c = pack;
  put_u64(c, entry(4) + 80, ~uint64_t(0));
  reseal(c);
  expect_rejected(c, "run past the end of the file");
  Bytes d = pack;
  put_u64(d, entry(0) + 72, 0);  // over the header
  reseal(d);
  expect_rejected(d, "inside the header or the table of contents");
}

TEST(PackFormat, RejectsOverlappingChunks) {
  Bytes pack = build_pack(sample_chunks());
  put_u64(pack, entry(4) + 72, u64_at(pack, entry(3) + 72));
  reseal(pack);
  expect_rejected(pack, "chunk 4 'geo/raw/0': stored bytes overlap chunk 3 'geo/big/0'");
}

TEST(PackFormat, RejectsMisalignedAndUnknownFields) {
  Bytes pack = build_pack(sample_chunks());
  Bytes a = pack;
  put_u64(a, entry(1) + 72, u64_at(pack, entry(1) + 72) + 8);
  reseal(a);
  expect_rejected(a, "chunk 1 'tex/noise': offset");
  Bytes b = pack;
  put_u32(b, entry(2) + 64, 7);
  reseal(b);
  expect_rejected(b, "chunk 2 'geo/empty/0': unknown kind 7");
  Bytes c = pack;
  put_u32(c, entry(2) + 68, 5);
  reseal(c);
  expect_rejected(c, "unknown codec 5");
  Bytes d = pack;
  std::memset(d.data() + entry(0), 'n', kMaxChunkName);
  reseal(d);
  expect_rejected(d, "chunk 0: name is not NUL-terminated");
  Bytes e = pack;
  put_u64(e, entry(3) + 88, kMaxDecodedChunkSize + 1);
  reseal(e);
  expect_rejected(e, "exceeds the limit");
  Bytes f = pack;
  f[entry(1) + 120] = 1;
  reseal(f);
  expect_rejected(f, "reserved bytes are not zero");
}

TEST(PackFormat, RejectsDuplicateNames) {
  Bytes pack = build_pack(sample_chunks());
  std::memset(pack.data() + entry(4), 0, kMaxChunkName);
  std::memcpy(pack.data() + entry(4), "geo/big/0", 9);
  reseal(pack);
  expect_rejected(pack, "chunk 4 'geo/big/0': duplicate name (also chunk 3)");
}

TEST(PackFormat, FlippedPayloadByteIsAChecksumErrorNamingTheChunk) {
  for (size_t i : {size_t(0), size_t(1), size_t(3)}) {
    Bytes pack = build_pack(sample_chunks());
    PackReader clean{std::span<const uint8_t>(pack)};
    pack[clean.chunk(i).offset + clean.chunk(i).stored_size / 2] ^= 0x10;
    PackReader r{std::span<const uint8_t>(pack)};  // the TOC is fine: opening succeeds
    std::string want =
        "chunk " + std::to_string(i) + " '" + r.chunk(i).name + "': checksum mismatch";
    EXPECT_EQ(error_of([&] { r.verify(i); }), want);
    EXPECT_EQ(error_of([&] { r.decode(i); }), want);
  }
}

// Rewrites chunk i's TOC entry and the checksum of its stored bytes, as a
// hostile writer would.
void rewrite_entry(Bytes& pack, size_t i, uint64_t stored_size, uint64_t decoded_size) {
  put_u64(pack, entry(i) + 80, stored_size);
  put_u64(pack, entry(i) + 88, decoded_size);
  put_u64(pack, entry(i) + 96, XXH3_64bits(pack.data() + u64_at(pack, entry(i) + 72), stored_size));
  reseal(pack);
}

TEST(PackFormat, DecodedSizeMismatch) {
  Bytes pack = build_pack(sample_chunks());
  const uint64_t stored = u64_at(pack, entry(3) + 80);
  const uint64_t decoded = u64_at(pack, entry(3) + 88);
  Bytes more = pack;
  rewrite_entry(more, 3, stored, decoded + 1);
  PackReader a{std::span<const uint8_t>(more)};
  // The frame headers' content sizes are checked against the TOC first.
  EXPECT_NE(error_of([&] { a.decode(3); })
                .find("chunk 3 'geo/big/0': the zstd frames hold 300000 bytes, the table of "
                      "contents says 300001"),
            std::string::npos)
      << error_of([&] { a.decode(3); });
  Bytes fewer = pack;
  rewrite_entry(fewer, 3, stored, decoded - 1);
  PackReader b{std::span<const uint8_t>(fewer)};
  EXPECT_NE(error_of([&] { b.decode(3); }).find("the table of contents says 299999"),
            std::string::npos);
  Bytes cut = pack;
  rewrite_entry(cut, 3, stored - 3, decoded);
  PackReader c{std::span<const uint8_t>(cut)};
  EXPECT_NE(error_of([&] { c.decode(3); }).find("chunk 3 'geo/big/0': "), std::string::npos);
  Bytes raw = pack;
  rewrite_entry(raw, 4, u64_at(pack, entry(4) + 80), 999);
  expect_rejected(raw, "chunk 4 'geo/raw/0': stored size 1000 differs from decoded size 999");
}

// Every truncation and every single-bit flip in the header and TOC, plus a
// sample across the payloads: each either opens and decodes or throws
// PackError. Nothing else (no crash, no other exception).
TEST(PackFormat, HostileBytesNeverEscapeAsAnythingButPackError) {
  Bytes pack = build_pack(sample_chunks());
  auto exercise = [](const Bytes& b) {
    try {
      PackReader r{std::span<const uint8_t>(b)};
      for (size_t i = 0; i < r.chunk_count(); ++i) {
        try {
          r.decode(i);
        } catch (const PackError&) {
        }
      }
    } catch (const PackError&) {
    }
  };
  for (size_t len = 0; len <= pack.size(); len += (len < 1024 ? 1 : 97))
    exercise(Bytes(pack.begin(), pack.begin() + len));
  for (size_t at = 0; at < entry(5); ++at) {
    Bytes b = pack;
    b[at] ^= uint8_t(1u << (at % 8));
    reseal(b);  // so the flip reaches the structural checks
    exercise(b);
  }
  for (size_t at = entry(5); at < pack.size(); at += 131) {
    Bytes b = pack;
    b[at] ^= 0xff;
    exercise(b);
  }
}

// ------------------------------------------------------------------ records

GeoBuffer sample_geobuffer() {
  GeoBuffer g;
  g.program = "static";
  g.material = 3;
  g.layout.attributes = {{"position", VertexFormat::Float32x3, 0},
                         {"uv0", VertexFormat::Float32x2, 12}};
  g.layout.stride = 20;
  g.vertex_count = 4;
  g.vertices = random_bytes(4 * 20, 3);
  g.index_size = 2;
  g.index_count = 6;
  g.indices = {0, 0, 1, 0, 2, 0, 2, 0, 3, 0, 0, 0};
  g.bounds_min = glm::vec3(-1.0f, -2.0f, -3.0f);
  g.bounds_max = glm::vec3(1.0f, 2.5f, 3.0f);
  return g;
}

void expect_same(const GeoBuffer& a, const GeoBuffer& b) {
  EXPECT_EQ(a.program, b.program);
  EXPECT_EQ(a.material, b.material);
  EXPECT_EQ(a.primitive, b.primitive);
  ASSERT_EQ(a.layout.attributes.size(), b.layout.attributes.size());
  for (size_t i = 0; i < a.layout.attributes.size(); ++i) {
    EXPECT_EQ(a.layout.attributes[i].semantic, b.layout.attributes[i].semantic);
    EXPECT_EQ(a.layout.attributes[i].format, b.layout.attributes[i].format);
    EXPECT_EQ(a.layout.attributes[i].offset, b.layout.attributes[i].offset);
  }
  EXPECT_EQ(a.layout.stride, b.layout.stride);
  EXPECT_EQ(a.vertex_count, b.vertex_count);
  EXPECT_EQ(a.vertices, b.vertices);
  EXPECT_EQ(a.index_size, b.index_size);
  EXPECT_EQ(a.index_count, b.index_count);
  EXPECT_EQ(a.indices, b.indices);
  EXPECT_EQ(a.bounds_min, b.bounds_min);
  EXPECT_EQ(a.bounds_max, b.bounds_max);
}

TEST(PackRecords, GeoBufferRoundTrip) {
  GeoBuffer g = sample_geobuffer();
  Bytes bytes = encode_geobuffer(g);
  expect_same(decode_geobuffer(bytes), g);

  GeoBuffer wide = g;  // 32-bit indices
  wide.index_size = 4;
  wide.indices.clear();
  for (uint32_t v : {0u, 1u, 2u, 2u, 3u, 0u})
    for (int k = 0; k < 4; ++k) wide.indices.push_back(uint8_t(v >> (8 * k)));
  expect_same(decode_geobuffer(encode_geobuffer(wide)), wide);
}

TEST(PackRecords, GeoBufferSectionsAreAlignedAndViewable) {
  GeoBuffer g = sample_geobuffer();
  Bytes pack = build_pack({{"geo/x/0", ChunkKind::GeoBuffer, Codec::None, encode_geobuffer(g)}});
  PackReader r{std::span<const uint8_t>(pack)};
  GeoBufferChunk c = parse_geobuffer_chunk(r.view(0));
  // Spans point into the pack itself, on 64-byte boundaries of the file.
  EXPECT_GE(c.vertices.data(), pack.data());
  EXPECT_LE(c.indices.data() + c.indices.size(), pack.data() + pack.size());
  EXPECT_EQ((c.vertices.data() - pack.data()) % 64, 0);
  EXPECT_EQ((c.indices.data() - pack.data()) % 64, 0);
  EXPECT_EQ(c.bounds_max[1], 2.5f);
  EXPECT_EQ(c.attributes[1].semantic, AttributeSemantic::Uv0);
}

TEST(PackRecords, GeoBufferRejectsBadBytes) {
  Bytes bytes = encode_geobuffer(sample_geobuffer());
  for (size_t len = 0; len < bytes.size(); ++len)
    EXPECT_THROW(decode_geobuffer(std::span<const uint8_t>(bytes.data(), len)), PackError) << len;
  Bytes longer = bytes;
  longer.push_back(0);
  EXPECT_THROW(decode_geobuffer(longer), PackError);
  Bytes bad_index = bytes;
  bad_index[bad_index.size() - 2] = 4;  // the last index names vertex 4 of 4
  EXPECT_NE(error_of([&] { decode_geobuffer(bad_index); }).find("not below the vertex count"),
            std::string::npos);
  Bytes big_count = bytes;
  put_u32(big_count, 48, 0xffffffffu);  // vertex count
  EXPECT_THROW(decode_geobuffer(big_count), PackError);
  Bytes bad_semantic = bytes;
  put_u32(bad_semantic, 128, 99);
  EXPECT_NE(error_of([&] { decode_geobuffer(bad_semantic); }).find("unknown semantic 99"),
            std::string::npos);
  Bytes outside_stride = bytes;
  put_u32(outside_stride, 128 + 16 + 8, 16);  // uv0 at 16 + 8 bytes > stride 20
  EXPECT_THROW(decode_geobuffer(outside_stride), PackError);

  GeoBuffer g = sample_geobuffer();
  g.layout.attributes[0].semantic = "wobble";
  EXPECT_THROW(encode_geobuffer(g), PackError);
  g = sample_geobuffer();
  g.vertices.pop_back();
  EXPECT_THROW(encode_geobuffer(g), PackError);
  g = sample_geobuffer();
  g.index_count = 5;
  g.indices.resize(10);
  EXPECT_NE(error_of([&] { encode_geobuffer(g); }).find("not a multiple of 3"), std::string::npos);
}

// Every attribute format (semantics 1..12 in the vertex layout), the other
// five semantics in two streams, flags, position decode and bounds.
GeoBuffer every_field_geobuffer() {
  GeoBuffer g;
  g.program = "dynamic";
  g.material = 7;
  g.dynamic = true;
  const char* semantics[12] = {"position", "normal",    "tangent", "uv0",
                               "uv1",      "color0",    "center",  "corner",
                               "size",     "other_end", "side",    "face_normal0"};
  uint32_t at = 0;
  for (uint32_t f = 1; f <= 12; ++f) {
    g.layout.attributes.push_back({semantics[f - 1], VertexFormat(f), at});
    at += (vertex_format_size(VertexFormat(f)) + 3) / 4 * 4;
  }
  g.layout.stride = at;
  g.vertex_count = 5;
  g.vertices = random_bytes(5 * size_t(at), 11);
  g.position_decode.offset = glm::vec3(-1.5f, 2.0f, 0.25f);
  g.position_decode.scale = glm::vec3(3.0f, 1.0f, 0.5f);
  g.index_size = 4;
  g.index_count = 6;
  for (uint32_t v : {0u, 1u, 2u, 2u, 3u, 4u})
    for (int k = 0; k < 4; ++k) g.indices.push_back(uint8_t(v >> (8 * k)));
  GeoStream planes;
  planes.name = "planes";
  planes.layout.attributes = {{"plane", VertexFormat::Float32x4, 0},
                              {"face_normal1", VertexFormat::Snorm8x4, 16},
                              {"edge_flags", VertexFormat::Uint32x1, 20}};
  planes.layout.stride = 24;
  planes.count = 3;
  planes.bytes = random_bytes(3 * 24, 12);
  GeoStream edges;
  edges.name = "edges";
  edges.layout.attributes = {{"edge", VertexFormat::Uint32x4, 0},
                             {"vertex_normal", VertexFormat::Float16x4, 16}};
  edges.layout.stride = 24;
  edges.count = 2;
  edges.bytes = random_bytes(2 * 24, 13);
  g.streams = {planes, edges};
  g.bounds_min = glm::vec3(-1.5f, 2.0f, 0.25f);
  g.bounds_max = glm::vec3(1.5f, 3.0f, 0.75f);
  return g;
}

void expect_same_everything(const GeoBuffer& a, const GeoBuffer& b) {
  expect_same(a, b);
  EXPECT_EQ(a.dynamic, b.dynamic);
  EXPECT_EQ(a.index_source, b.index_source);
  EXPECT_EQ(a.position_decode.offset, b.position_decode.offset);
  EXPECT_EQ(a.position_decode.scale, b.position_decode.scale);
  ASSERT_EQ(a.streams.size(), b.streams.size());
  for (size_t k = 0; k < a.streams.size(); ++k) {
    EXPECT_EQ(a.streams[k].name, b.streams[k].name);
    EXPECT_EQ(a.streams[k].count, b.streams[k].count);
    EXPECT_EQ(a.streams[k].bytes, b.streams[k].bytes);
    EXPECT_EQ(a.streams[k].layout.stride, b.streams[k].layout.stride);
    ASSERT_EQ(a.streams[k].layout.attributes.size(), b.streams[k].layout.attributes.size());
    for (size_t i = 0; i < a.streams[k].layout.attributes.size(); ++i) {
      EXPECT_EQ(a.streams[k].layout.attributes[i].semantic,
                b.streams[k].layout.attributes[i].semantic);
      EXPECT_EQ(a.streams[k].layout.attributes[i].format, b.streams[k].layout.attributes[i].format);
      EXPECT_EQ(a.streams[k].layout.attributes[i].offset, b.streams[k].layout.attributes[i].offset);
    }
  }
}

// A quad GeoBuffer drawing through the pack's shared quad indices.
GeoBuffer shared_quad_geobuffer(uint32_t quads) {
  GeoBuffer g;
  g.program = "sprites";
  g.layout.attributes = {{"center", VertexFormat::Float32x3, 0},
                         {"corner", VertexFormat::Float32x2, 12},
                         {"size", VertexFormat::Float32x1, 20}};
  g.layout.stride = 24;
  g.vertex_count = 4 * quads;
  g.vertices = random_bytes(size_t(g.vertex_count) * 24, 21);
  g.index_source = IndexSource::SharedQuads;
  g.index_count = 6 * quads;
  return g;
}

TEST(PackRecords, EveryFormatSemanticStreamAndIndexSourceRoundTrips) {
  GeoBuffer g = every_field_geobuffer();
  expect_same_everything(decode_geobuffer(encode_geobuffer(g)), g);
  for (Primitive p : {Primitive::Lines, Primitive::Points}) {
    GeoBuffer q = g;
    q.primitive = p;
    expect_same_everything(decode_geobuffer(encode_geobuffer(q)), q);
  }
  GeoBuffer quads = shared_quad_geobuffer(3);
  GeoBuffer back = decode_geobuffer(encode_geobuffer(quads));
  expect_same_everything(back, quads);
  EXPECT_TRUE(back.indices.empty());
  // Every semantic name maps to its id and back.
  for (uint32_t id = 1; id <= kMaxAttributeSemantic; ++id)
    EXPECT_EQ(semantic_from_name(semantic_name(AttributeSemantic(id))), AttributeSemantic(id));
  EXPECT_EQ(semantic_name(AttributeSemantic(kMaxAttributeSemantic + 1)), nullptr);

  // Through whole packs with every codec, and through the meshopt codec alone
  // (random bytes do not shrink, so the writer may store them as they are).
  for (const GeoBuffer& b : {g, quads}) {
    const Bytes raw = encode_geobuffer(b);
    EXPECT_EQ(decode_geobuffer_meshopt(encode_geobuffer_meshopt(raw), raw.size()), raw);
    for (Codec codec : {Codec::None, Codec::Zstd, Codec::MeshoptVertexIndex, Codec::MeshoptZstd}) {
      Bytes pack = build_pack({{"geo/x/0", ChunkKind::GeoBuffer, codec, raw}});
      PackReader r{std::span<const uint8_t>(pack)};
      EXPECT_EQ(r.decode(0), raw) << uint32_t(codec);
      expect_same_everything(decode_geobuffer(r.decode(0)), b);
    }
  }
}

TEST(PackRecords, GeoBufferSectionsAndStreamsAre64ByteAligned) {
  Bytes bytes = encode_geobuffer(every_field_geobuffer());
  Bytes pack = build_pack({{"geo/x/0", ChunkKind::GeoBuffer, Codec::None, bytes}});
  PackReader r{std::span<const uint8_t>(pack)};
  GeoBufferChunk c = parse_geobuffer_chunk(r.view(0));
  EXPECT_EQ((c.vertices.data() - pack.data()) % 64, 0);
  EXPECT_EQ((c.indices.data() - pack.data()) % 64, 0);
  ASSERT_EQ(c.streams.size(), 2u);
  for (const GeoStreamDesc& st : c.streams) EXPECT_EQ((st.bytes.data() - pack.data()) % 64, 0);
  EXPECT_EQ(c.flags, kGeoFlagDynamic);
  EXPECT_EQ(c.position_scale[0], 3.0f);
  EXPECT_EQ(c.streams[1].name, "edges");
  EXPECT_EQ(c.streams[1].bytes.data() + c.streams[1].bytes.size(), r.view(0).data() + bytes.size());
}

// Offsets in the encoding of every_field_geobuffer: header 128, 12 vertex attributes.
constexpr size_t kFirstAttribute = 128;
constexpr size_t kFirstStream = 128 + 12 * 16;

TEST(PackRecords, GeoBufferRejectsEachCorruptionOfTheNewFields) {
  const Bytes bytes = encode_geobuffer(every_field_geobuffer());
  auto rejected = [&](std::function<void(Bytes&)> edit, const std::string& why) {
    Bytes b = bytes;
    edit(b);
    std::string e = error_of([&] { decode_geobuffer(b); });
    EXPECT_NE(e.find(why), std::string::npos) << "wanted '" << why << "', got '" << e << "'";
  };
  rejected([](Bytes& b) { put_u32(b, kFirstAttribute + 4, 13); }, "unknown format 13");
  rejected([](Bytes& b) { put_u32(b, kFirstAttribute + 4, 0); }, "unknown format 0");
  rejected([](Bytes& b) { put_u32(b, kFirstAttribute, 18); }, "unknown semantic 18");
  rejected([](Bytes& b) { put_u32(b, kFirstStream + 48, 0); }, "unknown semantic 0");
  // Attribute 11 (uint32x4, 16 bytes) moved to the last 4 bytes of the stride.
  rejected([](Bytes& b) { put_u32(b, kFirstAttribute + 11 * 16 + 8, 80); }, "outside the");
  // Attribute 1 (float32x3) at an offset that is not a multiple of 4; attribute 4 (half) odd.
  rejected([](Bytes& b) { put_u32(b, kFirstAttribute + 16 + 8, 14); }, "component size");
  rejected([](Bytes& b) { put_u32(b, kFirstAttribute + 4 * 16 + 8, 5); }, "component size");
  rejected([](Bytes& b) { put_u32(b, kFirstAttribute + 16, 1); }, "appears twice");
  rejected([](Bytes& b) { put_u32(b, kFirstStream + 48 + 16, 16); }, "appears twice");
  rejected([](Bytes& b) { put_u32(b, kFirstStream + 40, 10); }, "need exactly");  // stream count
  rejected([](Bytes& b) { put_u32(b, kFirstStream + 36, 26); }, "stride 26");
  rejected([](Bytes& b) { b[kFirstStream] = 0; }, "stream 0: name padding is not zero");
  rejected([](Bytes& b) { put_u32(b, 116, 9); }, "stream count must be at most 8");
  rejected([](Bytes& b) { put_u32(b, 116, 3); }, "stream 2");
  rejected([](Bytes& b) { put_u32(b, 60, 2); }, "unknown flags 2");
  rejected([](Bytes& b) { put_u32(b, 112, 2); }, "unknown index source 2");
  rejected([](Bytes& b) { put_u32(b, 100, 0x7f800000u); }, "not finite");
  rejected([](Bytes& b) { b[b.size() - 24 * 2 - 1] = 1; }, "padding byte");
  // The last index of the index section names vertex 5 of 5.
  GeoBufferChunk c = parse_geobuffer_chunk(bytes);
  const size_t last_index = size_t(c.indices.data() - bytes.data()) + 20;
  rejected([&](Bytes& b) { put_u32(b, last_index, 5); }, "not below the vertex count 5");

  // Shared quads: own index bytes, vertex counts that are not quads, wrong index counts.
  GeoBuffer q = shared_quad_geobuffer(2);
  const Bytes quads = encode_geobuffer(q);
  Bytes b = quads;
  put_u32(b, 112, 0);  // now claims 12 own indices the chunk does not hold
  EXPECT_THROW(decode_geobuffer(b), PackError);
  b = quads;
  put_u32(b, 56, 6);
  EXPECT_NE(error_of([&] { decode_geobuffer(b); }).find("is not 6 * 2 quads"), std::string::npos);
  b = quads;
  put_u32(b, 48, 7);
  EXPECT_NE(error_of([&] { decode_geobuffer(b); }).find("multiple of 4"), std::string::npos);
  GeoBuffer bad = q;
  bad.indices = {0, 0, 1, 0, 2, 0};
  EXPECT_THROW(encode_geobuffer(bad), PackError);
  bad = q;
  bad.primitive = Primitive::Lines;
  EXPECT_NE(error_of([&] { encode_geobuffer(bad); }).find("need triangles"), std::string::npos);

  // The encoder refuses what the parser would reject.
  GeoBuffer g = every_field_geobuffer();
  g.streams[0].bytes.pop_back();
  EXPECT_NE(error_of([&] { encode_geobuffer(g); }).find("stream 0 'planes'"), std::string::npos);
  g = every_field_geobuffer();
  g.streams[1].name = "planes";
  EXPECT_NE(error_of([&] { encode_geobuffer(g); }).find("appears twice"), std::string::npos);
  g = every_field_geobuffer();
  g.streams[1].layout.attributes[0].semantic = "elbow";
  EXPECT_NE(error_of([&] { encode_geobuffer(g); }).find("unknown semantic 'elbow'"),
            std::string::npos);
}

TEST(PackRecords, QuadIndexChunkFollowsThePattern) {
  Bytes small = encode_quad_index_chunk(3, 2);
  QuadIndexChunk q = parse_quad_index_chunk(small);
  EXPECT_EQ(q.quad_count, 3u);
  ASSERT_EQ(q.indices.size(), 36u);
  const uint16_t want[6] = {8, 9, 10, 8, 10, 11};  // quad 2
  for (int i = 0; i < 6; ++i) EXPECT_EQ(q.indices[24 + 2 * i], want[i]);
  EXPECT_NO_THROW(encode_quad_index_chunk(16384, 2));  // 65536 vertices fit 16 bits
  EXPECT_THROW(encode_quad_index_chunk(16385, 2), PackError);
  EXPECT_EQ(parse_quad_index_chunk(encode_quad_index_chunk(16385, 4)).index_size, 4u);
  Bytes bad = small;
  bad[16 + 2] = 3;
  EXPECT_NE(error_of([&] { parse_quad_index_chunk(bad); }).find("quad pattern"), std::string::npos);
  bad = small;
  put_u32(bad, 8, 17);
  EXPECT_THROW(parse_quad_index_chunk(bad), PackError);
  EXPECT_THROW(parse_quad_index_chunk(std::span<const uint8_t>(small.data(), 20)), PackError);
}

TEST(PackRecords, TextureRoundTrip) {
  const int w = 3, h = 2;
  std::vector<uint16_t> rgba(w * h * 4);
  for (size_t i = 0; i < rgba.size(); ++i) rgba[i] = uint16_t(257 * (i * 11));
  rgba[0] = 65535;
  rgba[1] = 0;
  rgba[2] = 128;  // rounds to 0
  rgba[3] = 129;  // rounds to 1
  Bytes bytes = encode_texture_rgba8(rgba.data(), w, h, true);
  DecodedTexture t = decode_texture(bytes);
  EXPECT_EQ(t.width, w);
  EXPECT_EQ(t.height, h);
  EXPECT_EQ(t.format, PixelFormat::RGBA8_SRGB);
  ASSERT_EQ(t.levels.size(), 1u);
  ASSERT_EQ(t.levels[0].size(), size_t(w * h * 4));
  EXPECT_EQ(t.levels[0][0], 255);
  EXPECT_EQ(t.levels[0][1], 0);
  EXPECT_EQ(t.levels[0][2], 0);
  EXPECT_EQ(t.levels[0][3], 1);
  for (size_t i = 4; i < rgba.size(); ++i) EXPECT_EQ(t.levels[0][i], uint8_t(i * 11)) << i;
  EXPECT_EQ(decode_texture(encode_texture_rgba8(rgba.data(), w, h, false)).format,
            PixelFormat::RGBA8_UNORM);
  EXPECT_THROW(encode_texture_rgba8(rgba.data(), 0, h, true), PackError);
}

TEST(PackRecords, TextureMipLevelsAndRejects) {
  Bytes l0 = random_bytes(4 * 2 * 8, 1), l1 = random_bytes(2 * 1 * 8, 2), l2 = random_bytes(8, 3);
  TextureChunk t{4, 2, PixelFormat::RGBA16_UNORM, {l0, l1, l2}};
  Bytes bytes = encode_texture_chunk(t);
  TextureChunk back = parse_texture_chunk(bytes);
  ASSERT_EQ(back.levels.size(), 3u);
  EXPECT_EQ(Bytes(back.levels[2].begin(), back.levels[2].end()), l2);
  for (auto& level : back.levels) EXPECT_EQ((level.data() - bytes.data()) % 64, 0);
  for (size_t len = 0; len < bytes.size(); ++len)
    EXPECT_THROW(parse_texture_chunk(std::span<const uint8_t>(bytes.data(), len)), PackError);
  Bytes too_many = bytes;
  put_u32(too_many, 12, 4);  // 4x2 has 3 levels at most
  EXPECT_THROW(parse_texture_chunk(too_many), PackError);
  Bytes wrong_size = bytes;
  put_u64(wrong_size, 16, 1);
  EXPECT_THROW(parse_texture_chunk(wrong_size), PackError);
  Bytes huge = bytes;
  put_u32(huge, 0, 0x7fffffff);
  EXPECT_THROW(parse_texture_chunk(huge), PackError);
  t.levels.pop_back();
  t.levels[1] = l2;
  EXPECT_THROW(encode_texture_chunk(t), PackError);
}

}  // namespace
}  // namespace kiln
