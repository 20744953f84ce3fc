// Pack compression levels: every level decodes to the same chunks, Max is
// exactly one level-19 frame per chunk, Fast and Default split big chunks
// into independent frames, the bytes do not depend on the thread count, the
// chunk cache keeps levels apart, and the reader takes concatenated frames
// and nothing else.
#include <gtest/gtest.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <zstd.h>
#define XXH_INLINE_ALL
#include <xxhash.h>

#include "baker/mesh/primitives.h"
#include "formats/pack/geobuffer_codec.h"
#include "formats/pack/pack_reader.h"
#include "formats/pack/pack_writer.h"
#include "packer/pack_builder.h"
#include "packer/programs.h"
#include "support/memory_chunk_cache.h"
#include "support/op_harness.h"
#include "support/pack_editing.h"
#include "support/threads.h"

namespace kiln {
namespace {

using test::Bytes;

constexpr PackLevel kLevels[] = {PackLevel::Fast, PackLevel::Default, PackLevel::Max};

// One zstd frame at `level` as the writer makes it (content size, no checksum).
Bytes zstd_frame(std::span<const uint8_t> data, int level, bool content_size = true) {
  ZSTD_CCtx* cctx = ZSTD_createCCtx();
  ZSTD_CCtx_setParameter(cctx, ZSTD_c_compressionLevel, level);
  ZSTD_CCtx_setParameter(cctx, ZSTD_c_contentSizeFlag, content_size ? 1 : 0);
  ZSTD_CCtx_setParameter(cctx, ZSTD_c_checksumFlag, 0);
  Bytes out(ZSTD_compressBound(data.size()));
  const size_t n = ZSTD_compress2(cctx, out.data(), out.size(), data.data(), data.size());
  ZSTD_freeCCtx(cctx);
  EXPECT_FALSE(ZSTD_isError(n));
  out.resize(n);
  return out;
}

// The decoded size of each frame of `stored`, in order.
std::vector<uint64_t> frame_sizes(std::span<const uint8_t> stored) {
  std::vector<uint64_t> sizes;
  for (size_t at = 0; at < stored.size();) {
    const size_t n = ZSTD_findFrameCompressedSize(stored.data() + at, stored.size() - at);
    if (ZSTD_isError(n)) {
      ADD_FAILURE() << ZSTD_getErrorName(n);
      break;
    }
    sizes.push_back(ZSTD_getFrameContentSize(stored.data() + at, stored.size() - at));
    at += n;
  }
  return sizes;
}

std::shared_ptr<Texture> texture(const std::string& format, int side) {
  test::TestInputs none;
  auto noise = std::get<std::shared_ptr<Texture>>(
      test::run_op("texture.perlin", {{"width", side}, {"height", side}, {"octaves", 6}}, none));
  test::TestInputs in;
  in.add("in", noise);
  return std::get<std::shared_ptr<Texture>>(
      test::run_op("texture.format", {{"format", format}}, in));
}

// The chunks of a small real project: an icosphere (81,920 triangles) as
// float32 GeoBuffers with every attribute and zstd (a chunk of more than one
// frame) and as
// quantised GeoBuffers with meshopt_zstd, BC1, BC5 and RGBA8 textures.
struct Project {
  std::vector<std::shared_ptr<Texture>> textures{texture("bc1", 256), texture("bc5", 256),
                                                 texture("rgba8_srgb", 256)};
  std::vector<PackChunkInput> chunks;

  Project() {
    const Mesh sphere = make_icosphere(1.0f, 6);
    ProgramOptions quantised;
    quantised.position = PositionStorage::unorm16;
    quantised.normal = NormalStorage::oct16;
    quantised.uv = UvStorage::float16;
    ProgramOptions wide;  // 72-byte float32 vertices: a chunk of two frames
    wide.attributes = {"position", "normal", "tangent", "uv0", "uv1", "color0"};
    use_float32_storage(wide);
    std::vector<PackMeshExport> meshes(2);
    meshes[0] = {"float", "static", build_program(sphere, wide), {}, GeoCompression::zstd};
    meshes[1] = {
        "small", "static", build_program(sphere, quantised), {}, GeoCompression::meshopt_zstd};
    std::vector<PackTextureExport> exports;
    for (size_t i = 0; i < textures.size(); ++i)
      exports.push_back({std::to_string(i), textures[i].get(), Hash128{i, 1}});
    chunks = assemble_pack("p", meshes, exports);
  }
};

const Project& project() {
  static const Project p;
  return p;
}

// The project's first chunk stored with `codec`.
const PackChunkInput& first_with(Codec codec) {
  for (const PackChunkInput& c : project().chunks)
    if (c.codec == codec) return c;
  throw std::runtime_error("no chunk with that codec");
}

TEST(PackLevels, EveryLevelDecodesToTheSameChunks) {
  const std::vector<PackChunkInput>& chunks = project().chunks;
  bool split = false;
  for (PackLevel level : kLevels) {
    PackBuildStats stats;
    const Bytes pack = build_pack(chunks, nullptr, &stats, level);
    EXPECT_EQ(stats.level, level);
    PackReader r{std::span<const uint8_t>(pack)};
    ASSERT_EQ(r.chunk_count(), chunks.size());
    for (size_t i = 0; i < chunks.size(); ++i) {
      EXPECT_EQ(r.decode(i), chunks[i].data) << pack_level_name(level) << " " << chunks[i].name;
      if (r.chunk(i).codec == Codec::Zstd) split |= frame_sizes(r.stored(i)).size() > 1;
    }
  }
  EXPECT_TRUE(split) << "no chunk is big enough to be split into frames";
}

TEST(PackLevels, ChunksEncodedAheadLeaveThePackNothingToEncodeAndTheSameBytes) {
  const std::vector<PackChunkInput>& chunks = project().chunks;
  for (PackLevel level : kLevels) {
    SCOPED_TRACE(std::string(pack_level_name(level)));
    test::MemoryChunkCache cache;
    PackBuildStats ahead;
    encode_pack_chunks(chunks, cache, &ahead, level);
    EXPECT_GT(ahead.chunks_encoded, 0u);
    PackBuildStats stats;
    const Bytes pack = build_pack(chunks, &cache, &stats, level);
    EXPECT_EQ(stats.chunks_encoded, 0u);
    EXPECT_EQ(stats.chunks_cached, ahead.chunks_encoded + ahead.chunks_cached);
    EXPECT_EQ(pack, build_pack(chunks, nullptr, nullptr, level));
  }
}

TEST(PackLevels, MaxIsOneLevel19FramePerChunk) {
  const std::vector<PackChunkInput>& chunks = project().chunks;
  const Bytes pack = build_pack(chunks, nullptr, nullptr, PackLevel::Max);
  PackReader r{std::span<const uint8_t>(pack)};
  size_t checked = 0;
  for (size_t i = 0; i < chunks.size(); ++i) {
    const std::span<const uint8_t> stored = r.stored(i);
    if (r.chunk(i).codec == Codec::Zstd) {
      EXPECT_EQ(Bytes(stored.begin(), stored.end()), zstd_frame(chunks[i].data, 19))
          << chunks[i].name;
      ++checked;
    } else if (r.chunk(i).codec == Codec::MeshoptZstd) {
      EXPECT_EQ(Bytes(stored.begin(), stored.end()),
                zstd_frame(encode_geobuffer_meshopt(chunks[i].data), 19))
          << chunks[i].name;
      ++checked;
    }
  }
  EXPECT_GE(checked, chunks.size() - 1);  // all but perhaps the shared quad indices
}

TEST(PackLevels, FastAndDefaultSplitBigChunksIntoIndependentFrames) {
  // A float32 GeoBuffer-sized chunk of 2.5 frames: its frames are the
  // slices compressed on their own.
  Bytes data(kPackFrameBytes * 5 / 2);
  for (size_t i = 0; i < data.size(); ++i) data[i] = uint8_t((i * i) >> 9);
  const std::vector<PackChunkInput> chunks{{"geo/big/0", ChunkKind::GeoBuffer, Codec::Zstd, data}};
  for (PackLevel level : {PackLevel::Fast, PackLevel::Default}) {
    const Bytes pack = build_pack(chunks, nullptr, nullptr, level);
    PackReader r{std::span<const uint8_t>(pack)};
    const std::span<const uint8_t> stored = r.stored(0);
    EXPECT_EQ(frame_sizes(stored),
              (std::vector<uint64_t>{kPackFrameBytes, kPackFrameBytes, kPackFrameBytes / 2}));
    const int zl = zstd_settings(level, ChunkKind::GeoBuffer, Codec::Zstd).level;
    Bytes expected;
    for (size_t at = 0; at < data.size(); at += kPackFrameBytes) {
      const Bytes f = zstd_frame(
          std::span(data).subspan(at, std::min<size_t>(kPackFrameBytes, data.size() - at)), zl);
      expected.insert(expected.end(), f.begin(), f.end());
    }
    EXPECT_EQ(Bytes(stored.begin(), stored.end()), expected) << pack_level_name(level);
    EXPECT_EQ(r.decode(0), data);
  }
  EXPECT_EQ(zstd_settings(PackLevel::Max, ChunkKind::GeoBuffer, Codec::Zstd), ZstdSettings{});
}

TEST(PackLevels, SameBytesOnOneAndManyThreads) {
  const std::vector<PackChunkInput>& chunks = project().chunks;
  for (PackLevel level : kLevels) {
    auto build = [&] { return build_pack(chunks, nullptr, nullptr, level); };
    EXPECT_EQ(test::on_threads(1, build), test::on_threads(test::kManyThreads, build))
        << pack_level_name(level);
  }
}

TEST(PackLevels, CachedEncodingsAreNotTakenForAnotherLevel) {
  const std::vector<PackChunkInput>& chunks = project().chunks;
  test::MemoryChunkCache cache;
  for (PackLevel level : kLevels) {
    PackBuildStats stats;
    const Bytes cached = build_pack(chunks, &cache, &stats, level);
    EXPECT_EQ(cached, build_pack(chunks, nullptr, nullptr, level)) << pack_level_name(level);
    EXPECT_EQ(stats.chunks_cached, 0u) << pack_level_name(level);
  }
  for (const PackChunkInput& c : chunks) {
    if (c.codec != Codec::Zstd && c.codec != Codec::MeshoptZstd) continue;
    if (zstd_settings(PackLevel::Fast, c.kind, c.codec) !=
        zstd_settings(PackLevel::Default, c.kind, c.codec)) {
      EXPECT_NE(chunk_encoding_key(c, PackLevel::Fast), chunk_encoding_key(c, PackLevel::Default));
    }
    EXPECT_NE(chunk_encoding_key(c, PackLevel::Fast), chunk_encoding_key(c, PackLevel::Max));
  }
  // Codecs without zstd encode the same at every level.
  PackChunkInput draco = first_with(Codec::Zstd);
  draco.codec = Codec::Draco;
  EXPECT_EQ(chunk_encoding_key(draco, PackLevel::Fast), chunk_encoding_key(draco, PackLevel::Max));
}

// A pack whose chunk 0 stores `stored` with `codec` and decodes to
// `decoded_size` bytes (checksums resealed), built from a codec None chunk.
Bytes pack_storing(const Bytes& stored, Codec codec, uint64_t decoded_size) {
  Bytes pack = build_pack({{"geo/x/0", ChunkKind::GeoBuffer, Codec::None, stored}});
  test::put_u32(pack, test::entry(0) + 68, uint32_t(codec));
  test::put_u64(pack, test::entry(0) + 88, decoded_size);
  test::reseal_all(pack);
  return pack;
}

TEST(PackLevels, ReaderTakesConcatenatedFramesOnly) {
  Bytes a(100000), b(70000);
  for (size_t i = 0; i < a.size(); ++i) a[i] = uint8_t(i % 251);
  for (size_t i = 0; i < b.size(); ++i) b[i] = uint8_t(i % 13);
  Bytes ab = a;
  ab.insert(ab.end(), b.begin(), b.end());
  Bytes two = zstd_frame(a, 3);
  const Bytes fb = zstd_frame(b, 9);
  two.insert(two.end(), fb.begin(), fb.end());
  auto decode = [](const Bytes& pack) {
    PackReader r{std::span<const uint8_t>(pack)};
    return r.decode(0);
  };
  EXPECT_EQ(decode(pack_storing(two, Codec::Zstd, ab.size())), ab);

  auto rejected = [&](Bytes stored, uint64_t size, const std::string& what) {
    const std::string e = test::error_of([&] { decode(pack_storing(stored, Codec::Zstd, size)); });
    EXPECT_NE(e.find(what), std::string::npos) << e;
  };
  rejected(two, ab.size() - 1, "the zstd frames hold 170000 bytes, the table of contents says");
  Bytes skippable = two;
  for (uint8_t v : {0x50, 0x2a, 0x4d, 0x18, 0x01, 0x00, 0x00, 0x00, 0x00}) skippable.push_back(v);
  rejected(skippable, ab.size(), "frame 2 (at byte");
  rejected(skippable, ab.size(), "not a zstd frame");
  Bytes unsized = zstd_frame(a, 3);
  const Bytes fu = zstd_frame(b, 3, false);
  unsized.insert(unsized.end(), fu.begin(), fu.end());
  rejected(unsized, ab.size(), "frame 1 (at byte");
  rejected(unsized, ab.size(), "does not record its content size");
  Bytes trailing = two;
  trailing.push_back(0);
  rejected(trailing, ab.size(), "frame 2");
}

TEST(PackLevels, ReaderTakesMeshoptBytesInSeveralFrames) {
  const PackChunkInput& geo = first_with(Codec::MeshoptZstd);
  const Bytes m = encode_geobuffer_meshopt(geo.data);
  const size_t half = m.size() / 2;
  Bytes stored = zstd_frame(std::span(m).first(half), 6);
  const Bytes rest = zstd_frame(std::span(m).subspan(half), 6);
  stored.insert(stored.end(), rest.begin(), rest.end());
  const Bytes pack = pack_storing(stored, Codec::MeshoptZstd, geo.data.size());
  PackReader r{std::span<const uint8_t>(pack)};
  EXPECT_EQ(r.decode(0), geo.data);
}

}  // namespace
}  // namespace kiln
