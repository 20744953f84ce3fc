// Pack chunk encodings kept in the on-disk cache, for build_pack.
#pragma once

#include <atomic>
#include <map>
#include <mutex>

#include "baker/cache/local_cache.h"
#include "formats/pack/pack_writer.h"

namespace kiln {

// build_pack's ChunkEncodingCache over a CacheStore: each encoding is stored
// under kind "chunk" and its chunk_encoding_key. The store checks every
// entry on read, so a damaged one is a miss.
class StoredChunkEncodings final : public ChunkEncodingCache {
 public:
  explicit StoredChunkEncodings(CacheStore& cache) : cache_(cache) {}
  std::optional<std::vector<uint8_t>> get(const ChunkKey& key) override;
  void put(const ChunkKey& key, std::span<const uint8_t> bytes) override;

 private:
  CacheStore& cache_;
};

// One bake's encodings in memory, in front of `next` (the store's, or none):
// each export's chunks are encoded as soon as the export is built, beside
// the ops still running, and the pack takes them from here. It counts the
// lookups that found an encoding made in this bake, so that the pack's
// report can still say which chunks the bake encoded and which it found.
class BakeChunkEncodings final : public ChunkEncodingCache {
 public:
  explicit BakeChunkEncodings(ChunkEncodingCache* next) : next_(next) {}
  std::optional<std::vector<uint8_t>> get(const ChunkKey& key) override;
  void put(const ChunkKey& key, std::span<const uint8_t> bytes) override;

  // Lookups so far that found an encoding put here (made by this bake).
  size_t own_hits() const { return own_hits_; }

 private:
  struct Entry {
    std::vector<uint8_t> bytes;
    bool own = false;  // put here, not found in `next`
  };
  static std::pair<uint64_t, uint64_t> id(const ChunkKey& k) { return {k.hi, k.lo}; }

  ChunkEncodingCache* next_;
  std::mutex mutex_;
  std::map<std::pair<uint64_t, uint64_t>, Entry> entries_;
  std::atomic<size_t> own_hits_{0};
};

}  // namespace kiln
