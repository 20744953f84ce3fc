// Writes `.kpack` files (format: formats/pack/SPEC.md).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "formats/pack/pack_format.h"
#include "formats/pack/pack_level.h"

namespace kiln {

// zstd level of PackLevel::Max, for every chunk.
inline constexpr int kPackZstdLevel = 19;

// Decoded bytes per zstd frame when a level splits chunks (SPEC.md,
// "Compression levels"). A constant, so that the frames, compressed in
// parallel, do not depend on the thread count.
inline constexpr uint64_t kPackFrameBytes = uint64_t(2) << 20;

// How the zstd step of one chunk is done: the level, and the decoded bytes
// per frame (0: the whole chunk as one frame).
struct ZstdSettings {
  int level = kPackZstdLevel;
  uint64_t frame_bytes = 0;
  bool operator==(const ZstdSettings&) const = default;
};

// The zstd settings a pack level uses for a chunk of this kind and codec
// (only Codec::Zstd and Codec::MeshoptZstd use zstd). Max is level 19 in one
// frame for every chunk, the other levels split big chunks into frames of
// kPackFrameBytes.
ZstdSettings zstd_settings(PackLevel level, ChunkKind kind, Codec codec);

struct PackChunkInput {
  std::string name;  // unique within the pack, 1 to kMaxChunkName - 1 bytes, no NUL
  ChunkKind kind = ChunkKind::Meta;
  // How to store it; falls back to None when not smaller (MeshoptZstd first to
  // MeshoptVertexIndex when zstd does not help). Meshopt codecs need a valid
  // GeoBuffer chunk.
  Codec codec = Codec::Zstd;
  std::vector<uint8_t> data;  // decoded bytes, at most kMaxDecodedChunkSize
};

// A content hash naming one chunk's encoding (chunk_encoding_key).
struct ChunkKey {
  uint64_t hi = 0;
  uint64_t lo = 0;
  bool operator==(const ChunkKey&) const = default;
};

// Bumped whenever an encoder's settings change (the zstd level, Draco's or
// meshoptimizer's options), so that no earlier encoding is taken for a new one.
inline constexpr uint32_t kChunkEncodingVersion = 1;

// XXH3-128 of everything a chunk's stored form depends on: its codec and
// decoded bytes, the zstd settings `level` gives it (so that levels whose
// settings differ never share encodings), kChunkEncodingVersion and the zstd,
// meshoptimizer and Draco library versions. The name does not count, nor the
// kind but through the settings.
ChunkKey chunk_encoding_key(const PackChunkInput& chunk, PackLevel level = PackLevel::Default);

// Encodings kept from earlier builds. Encoding at zstd level 19 or Draco is
// most of a pack's build time, and a re-bake usually changes few chunks;
// build_pack asks here before encoding a chunk and offers every encoding it
// computed. get returns exactly the bytes put under the key, or nothing (a
// damaged entry must be nothing). Called from several threads at once.
class ChunkEncodingCache {
 public:
  virtual ~ChunkEncodingCache() = default;
  virtual std::optional<std::vector<uint8_t>> get(const ChunkKey& key) = 0;
  virtual void put(const ChunkKey& key, std::span<const uint8_t> bytes) = 0;
};

// What one build_pack spent on encoding.
struct PackBuildStats {
  size_t chunks_encoded = 0;             // encoded by this build
  size_t chunks_cached = 0;              // taken from the ChunkEncodingCache or an identical chunk
  double encode_ms = 0.0;                // the encoded chunks' encoding times, summed
  PackLevel level = PackLevel::Default;  // the level the pack was built at
};

// Serialises the chunks, in the given order, into pack bytes, encoding
// chunks (and the frames of big chunks) in parallel (TBB) at `level`.
// Deterministic: the same chunks and level give the same bytes, with or
// without a cache, whatever the thread count. Throws PackError naming the
// chunk when a name, kind, codec or size is invalid.
std::vector<uint8_t> build_pack(const std::vector<PackChunkInput>& chunks,
                                ChunkEncodingCache* cache = nullptr,
                                PackBuildStats* stats = nullptr,
                                PackLevel level = PackLevel::Default);

// The encoding half of build_pack: every chunk checked and encoded (or found
// in `cache`) and the encodings offered to `cache`, without laying out a
// pack. For encoding chunks early, ahead of the build_pack that takes them.
void encode_pack_chunks(const std::vector<PackChunkInput>& chunks, ChunkEncodingCache& cache,
                        PackBuildStats* stats = nullptr, PackLevel level = PackLevel::Default);

// build_pack, then an atomic write (temporary file and rename).
void write_pack(const std::filesystem::path& path, const std::vector<PackChunkInput>& chunks,
                PackLevel level = PackLevel::Default);

}  // namespace kiln
