#include "formats/pack/pack_writer.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string_view>

#include <meshoptimizer.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <zstd.h>
#define XXH_INLINE_ALL
#include <xxhash.h>

#include "formats/io/atomic_file.h"
#include "formats/pack/draco_codec.h"
#include "formats/pack/geobuffer_codec.h"
#include "formats/pack/pack_bytes.h"

namespace kiln {

namespace {

using namespace pack_bytes;

std::string chunk_label(size_t i, const std::string& name) {
  return "chunk " + std::to_string(i) + " '" + name + "'";
}

void check_input(size_t i, const PackChunkInput& c, std::set<std::string_view>& names) {
  std::string label = chunk_label(i, c.name);
  if (c.name.empty()) throw PackError("chunk " + std::to_string(i) + ": empty name");
  if (c.name.size() >= kMaxChunkName)
    throw PackError(label + ": name is " + std::to_string(c.name.size()) + " bytes, at most " +
                    std::to_string(kMaxChunkName - 1) + " allowed");
  if (c.name.find('\0') != std::string::npos) throw PackError(label + ": name contains a NUL");
  if (!names.insert(c.name).second) throw PackError(label + ": duplicate name");
  if (c.kind != ChunkKind::Meta && c.kind != ChunkKind::GeoBuffer && c.kind != ChunkKind::Texture &&
      c.kind != ChunkKind::QuadIndices)
    throw PackError(label + ": unknown kind " + std::to_string(uint32_t(c.kind)));
  if (uint32_t(c.codec) > uint32_t(Codec::Draco))
    throw PackError(label + ": unknown codec " + std::to_string(uint32_t(c.codec)));
  if ((c.codec == Codec::MeshoptVertexIndex || c.codec == Codec::MeshoptZstd) &&
      c.kind != ChunkKind::GeoBuffer)
    throw PackError(label + ": meshopt codecs are for GeoBuffer chunks only");
  if (c.codec == Codec::Draco && c.kind != ChunkKind::GeoBuffer)
    throw PackError(label + ": the Draco codec is for GeoBuffer chunks only");
  if (c.data.size() > kMaxDecodedChunkSize)
    throw PackError(label + ": " + std::to_string(c.data.size()) +
                    " bytes, more than the limit of " + std::to_string(kMaxDecodedChunkSize));
}

struct CCtxDeleter {
  void operator()(ZSTD_CCtx* c) const { ZSTD_freeCCtx(c); }
};

// Compresses `data` as one zstd frame. Single-threaded with explicit
// parameters, so the frame depends only on the input, the level and the
// library version.
std::vector<uint8_t> compress_frame(std::span<const uint8_t> data, int level,
                                    const std::string& label) {
  std::unique_ptr<ZSTD_CCtx, CCtxDeleter> cctx(ZSTD_createCCtx());
  if (!cctx) throw PackError("zstd: cannot create a compression context");
  ZSTD_CCtx_setParameter(cctx.get(), ZSTD_c_compressionLevel, level);
  ZSTD_CCtx_setParameter(cctx.get(), ZSTD_c_nbWorkers, 0);
  ZSTD_CCtx_setParameter(cctx.get(), ZSTD_c_contentSizeFlag, 1);
  ZSTD_CCtx_setParameter(cctx.get(), ZSTD_c_checksumFlag, 0);  // the TOC holds an XXH3 checksum
  std::vector<uint8_t> out(ZSTD_compressBound(data.size()));
  size_t n = ZSTD_compress2(cctx.get(), out.data(), out.size(), data.data(), data.size());
  if (ZSTD_isError(n)) throw PackError(label + ": zstd: " + ZSTD_getErrorName(n));
  out.resize(n);
  return out;
}

// Compresses `data` as zstd frames of s.frame_bytes decoded bytes each (the
// last one shorter), one TBB task per frame, concatenated in order: the
// bytes do not depend on which thread compressed which frame.
std::vector<uint8_t> compress(std::span<const uint8_t> data, const ZstdSettings& s,
                              const std::string& label) {
  if (s.frame_bytes == 0 || data.size() <= s.frame_bytes)
    return compress_frame(data, s.level, label);
  const size_t step = size_t(s.frame_bytes);
  std::vector<std::vector<uint8_t>> frames((data.size() + step - 1) / step);
  tbb::parallel_for(size_t(0), frames.size(), size_t(1), [&](size_t k) {
    frames[k] = compress_frame(data.subspan(k * step, std::min(step, data.size() - k * step)),
                               s.level, label);
  });
  size_t total = 0;
  for (const std::vector<uint8_t>& f : frames) total += f.size();
  std::vector<uint8_t> out;
  out.reserve(total);
  for (const std::vector<uint8_t>& f : frames) out.insert(out.end(), f.begin(), f.end());
  return out;
}

// A chunk as the pack stores it.
struct EncodedChunk {
  Codec codec = Codec::None;   // None: stored as given (encoding saved nothing)
  std::vector<uint8_t> bytes;  // the stored bytes, empty with Codec::None
  uint64_t decoded_size = 0;   // what a reader gets back (Draco's differs from the input)
};

EncodedChunk encode_chunk(const PackChunkInput& c, PackLevel level, const std::string& label) {
  const ZstdSettings zstd = zstd_settings(level, c.kind, c.codec);
  EncodedChunk out;
  out.decoded_size = c.data.size();
  std::vector<uint8_t> z;
  uint64_t decoded_size = c.data.size();
  Codec codec = c.codec;
  if (c.codec == Codec::Zstd) {
    z = compress(c.data, zstd, label);
  } else if (c.codec == Codec::Draco) {
    try {
      DracoEncoded d = encode_geobuffer_draco(c.data);
      // The reader must get exactly the decoded chunk computed here.
      if (decode_geobuffer_draco(d.stored, d.decoded.size()) != d.decoded)
        throw PackError("draco: the encoded chunk does not decode to the same bytes");
      z = std::move(d.stored);
      decoded_size = d.decoded.size();
    } catch (const PackError& e) {
      throw PackError(label + ": " + e.what());
    }
  } else {
    try {
      z = encode_geobuffer_meshopt(c.data);
      // The reader must get the chunk back exactly.
      if (decode_geobuffer_meshopt(z, c.data.size()) != c.data)
        throw PackError("meshopt: the encoded chunk does not decode to the same bytes");
    } catch (const PackError& e) {
      throw PackError(label + ": " + e.what());
    }
    if (c.codec == Codec::MeshoptZstd) {
      std::vector<uint8_t> zz = compress(z, zstd, label);
      if (zz.size() < z.size())
        z = std::move(zz);
      else
        codec = Codec::MeshoptVertexIndex;
    }
  }
  // Stored as is unless encoding saves at least one byte.
  if (z.size() < c.data.size()) {
    out.codec = codec;
    out.bytes = std::move(z);
    out.decoded_size = decoded_size;
  }
  return out;
}

// An encoding as a ChunkEncodingCache keeps it: codec (u32), decoded size
// (u64), then the stored bytes.
std::vector<uint8_t> serialize_encoding(const EncodedChunk& e) {
  std::vector<uint8_t> out(12 + e.bytes.size());
  store_u32(out.data(), uint32_t(e.codec));
  store_u64(out.data() + 4, e.decoded_size);
  if (!e.bytes.empty()) std::memcpy(out.data() + 12, e.bytes.data(), e.bytes.size());
  return out;
}

// Back from serialize_encoding; nothing when the bytes cannot be an encoding
// of `c` (the cache is trusted to return what was put, but a key collision or
// a cache bug must not produce a pack that does not read back).
std::optional<EncodedChunk> parse_encoding(std::span<const uint8_t> bytes,
                                           const PackChunkInput& c) {
  if (bytes.size() < 12) return std::nullopt;
  EncodedChunk e;
  const uint32_t codec = load_u32(bytes.data());
  e.decoded_size = load_u64(bytes.data() + 4);
  e.bytes.assign(bytes.begin() + 12, bytes.end());
  if (codec == uint32_t(Codec::None)) {
    if (!e.bytes.empty() || e.decoded_size != c.data.size()) return std::nullopt;
    return e;
  }
  e.codec = Codec(codec);
  const bool fits = c.codec == Codec::MeshoptZstd
                        ? e.codec == Codec::MeshoptZstd || e.codec == Codec::MeshoptVertexIndex
                        : e.codec == c.codec;
  if (!fits || e.bytes.empty() || e.bytes.size() >= c.data.size()) return std::nullopt;
  if (e.codec != Codec::Draco && e.decoded_size != c.data.size()) return std::nullopt;
  if (e.codec == Codec::Draco && e.decoded_size > kMaxDecodedChunkSize) return std::nullopt;
  return e;
}

}  // namespace

ZstdSettings zstd_settings(PackLevel level, ChunkKind kind, Codec codec) {
  ZstdSettings s;
  if (level == PackLevel::Max) return s;
  s.frame_bytes = kPackFrameBytes;
  if (level == PackLevel::Fast) {
    s.level = 1;
    return s;
  }
  // Default: per chunk kind and codec, a level about ten times faster than
  // 19 (docs/pack-performance.md, "Compression levels", has the sizes).
  if (codec == Codec::MeshoptZstd)
    s.level = 6;
  else if (kind == ChunkKind::Meta)
    s.level = 19;  // small JSON: its time does not count
  else
    s.level = 9;  // textures, float GeoBuffers, shared quad indices
  return s;
}

ChunkKey chunk_encoding_key(const PackChunkInput& chunk, PackLevel level) {
  XXH3_state_t state;
  XXH3_128bits_reset(&state);
  // Codecs without zstd are the same at every level. A single frame at level
  // 19 gives the text keys had before levels, so that earlier encodings stay
  // usable.
  const bool zstd = chunk.codec == Codec::Zstd || chunk.codec == Codec::MeshoptZstd;
  const ZstdSettings s = zstd ? zstd_settings(level, chunk.kind, chunk.codec) : ZstdSettings{};
  std::string settings = " level " + std::to_string(s.level);
  if (s.frame_bytes != 0) settings += " frames of " + std::to_string(s.frame_bytes);
  const std::string versions = "kiln chunk encoding " + std::to_string(kChunkEncodingVersion) +
                               " zstd " + std::to_string(ZSTD_versionNumber()) + settings +
                               " meshopt " + std::to_string(MESHOPTIMIZER_VERSION) + " draco " +
                               draco_library_version() + " codec " +
                               std::to_string(uint32_t(chunk.codec)) + "\n";
  XXH3_128bits_update(&state, versions.data(), versions.size());
  XXH3_128bits_update(&state, chunk.data.data(), chunk.data.size());
  const XXH128_hash_t h = XXH3_128bits_digest(&state);
  return {h.high64, h.low64};
}

namespace {

// Every chunk's stored form, in parallel (see build_pack), with the cache's
// encodings where it has them; `stats` (optional) counts them.
std::vector<EncodedChunk> encode_chunks(const std::vector<PackChunkInput>& chunks,
                                        ChunkEncodingCache* cache, PackBuildStats* stats,
                                        PackLevel level) {
  // Stored bytes first, so that every offset is known before anything is
  // laid out. Each chunk is encoded on its own, so the order in which the
  // tasks run cannot change any byte; chunks of the same bytes and codec
  // (a texture stored as sRGB and linear) are encoded once.
  std::vector<EncodedChunk> encoded(chunks.size());
  std::vector<ChunkKey> keys(chunks.size());
  auto encodable = [&](size_t i) {
    return chunks[i].codec != Codec::None && !chunks[i].data.empty();
  };
  tbb::parallel_for(size_t(0), chunks.size(), size_t(1), [&](size_t i) {
    encoded[i].decoded_size = chunks[i].data.size();
    if (encodable(i)) keys[i] = chunk_encoding_key(chunks[i], level);
  });
  std::vector<size_t> first(chunks.size());  // the chunk whose encoding i takes
  std::vector<size_t> todo;                  // chunks to encode or look up
  std::map<std::pair<uint64_t, uint64_t>, size_t> seen;
  for (size_t i = 0; i < chunks.size(); ++i) {
    first[i] = i;
    if (!encodable(i)) continue;
    auto [it, inserted] = seen.emplace(std::pair(keys[i].hi, keys[i].lo), i);
    first[i] = it->second;
    if (inserted) todo.push_back(i);
  }
  // Largest first, each worker taking the next, so that one big chunk
  // started last does not leave the other workers idle at the end.
  std::stable_sort(todo.begin(), todo.end(), [&](size_t a, size_t b) {
    return chunks[a].data.size() > chunks[b].data.size();
  });
  std::vector<double> encode_ms(chunks.size(), -1.0);  // -1: not encoded here
  std::atomic<size_t> next{0};
  const int workers =
      std::max(1, std::min(tbb::this_task_arena::max_concurrency(), int(todo.size())));
  tbb::parallel_for(0, workers, 1, [&](int) {
    for (size_t k; (k = next.fetch_add(1)) < todo.size();) {
      const size_t i = todo[k];
      const PackChunkInput& c = chunks[i];
      if (cache)
        if (std::optional<std::vector<uint8_t>> hit = cache->get(keys[i]))
          if (std::optional<EncodedChunk> e = parse_encoding(*hit, c)) {
            encoded[i] = std::move(*e);
            continue;
          }
      const auto t0 = std::chrono::steady_clock::now();
      encoded[i] = encode_chunk(c, level, chunk_label(i, c.name));
      encode_ms[i] =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      if (cache) cache->put(keys[i], serialize_encoding(encoded[i]));
    }
  });
  for (size_t i = 0; i < chunks.size(); ++i)
    if (first[i] != i) encoded[i] = encoded[first[i]];
  if (stats) {
    *stats = {};
    stats->level = level;
    for (size_t i = 0; i < chunks.size(); ++i) {
      if (!encodable(i)) continue;
      if (encode_ms[i] < 0.0) {
        ++stats->chunks_cached;
      } else {
        ++stats->chunks_encoded;
        stats->encode_ms += encode_ms[i];
      }
    }
  }
  return encoded;
}

// Every chunk checked before anything is encoded.
void check_chunks(const std::vector<PackChunkInput>& chunks) {
  std::set<std::string_view> names;
  for (size_t i = 0; i < chunks.size(); ++i) check_input(i, chunks[i], names);
  if (chunks.size() > UINT32_MAX) throw PackError("too many chunks");
}

}  // namespace

void encode_pack_chunks(const std::vector<PackChunkInput>& chunks, ChunkEncodingCache& cache,
                        PackBuildStats* stats, PackLevel level) {
  check_chunks(chunks);
  encode_chunks(chunks, &cache, stats, level);
}

std::vector<uint8_t> build_pack(const std::vector<PackChunkInput>& chunks,
                                ChunkEncodingCache* cache, PackBuildStats* stats, PackLevel level) {
  check_chunks(chunks);
  const std::vector<EncodedChunk> encoded = encode_chunks(chunks, cache, stats, level);
  std::vector<Codec> codecs(chunks.size());
  for (size_t i = 0; i < chunks.size(); ++i) codecs[i] = encoded[i].codec;
  auto decoded_size = [&](size_t i) -> uint64_t { return encoded[i].decoded_size; };
  auto stored = [&](size_t i) -> const std::vector<uint8_t>& {
    return codecs[i] != Codec::None ? encoded[i].bytes : chunks[i].data;
  };

  const uint64_t toc_offset = kPackHeaderSize;
  const uint64_t toc_size = uint64_t(chunks.size()) * kPackTocEntrySize;
  std::vector<uint64_t> offsets(chunks.size());
  uint64_t at = align_up(toc_offset + toc_size, kPackAlignment);
  for (size_t i = 0; i < chunks.size(); ++i) {
    offsets[i] = at;
    at = align_up(at + stored(i).size(), kPackAlignment);
  }
  const uint64_t file_size = at;

  std::vector<uint8_t> out(file_size, 0);  // zero padding everywhere by construction
  uint8_t* toc = out.data() + toc_offset;
  for (size_t i = 0; i < chunks.size(); ++i) {
    const std::vector<uint8_t>& s = stored(i);
    uint8_t* e = toc + i * kPackTocEntrySize;
    std::memcpy(e, chunks[i].name.data(), chunks[i].name.size());
    store_u32(e + 64, uint32_t(chunks[i].kind));
    store_u32(e + 68, uint32_t(codecs[i]));
    store_u64(e + 72, offsets[i]);
    store_u64(e + 80, s.size());
    store_u64(e + 88, decoded_size(i));
    store_u64(e + 96, XXH3_64bits(s.data(), s.size()));
    if (!s.empty()) std::memcpy(out.data() + offsets[i], s.data(), s.size());
  }

  uint8_t* h = out.data();
  std::memcpy(h, kPackMagic, sizeof(kPackMagic));
  store_u32(h + 8, kPackVersion);
  store_u32(h + 12, 0);  // flags
  store_u32(h + 16, uint32_t(chunks.size()));
  store_u64(h + 24, toc_offset);
  store_u64(h + 32, file_size);
  store_u64(h + 40, XXH3_64bits(toc, toc_size));
  store_u64(h + 56, XXH3_64bits(h, 56));
  return out;
}

void write_pack(const std::filesystem::path& path, const std::vector<PackChunkInput>& chunks,
                PackLevel level) {
  std::vector<uint8_t> bytes = build_pack(chunks, nullptr, nullptr, level);
  write_file_atomic(path, bytes);
}

}  // namespace kiln
