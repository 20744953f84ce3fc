// Pack chunk encodings kept in the on-disk cache, for build_pack.
#pragma once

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

}  // namespace kiln
