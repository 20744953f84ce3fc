// Pack chunk encodings kept in the on-disk cache, for build_pack.
#pragma once

#include "baker/cache/local_cache.h"
#include "formats/pack/pack_writer.h"

namespace kiln {

// build_pack's ChunkEncodingCache over a LocalCache: each encoding is stored
// under kind "chunk" and its chunk_encoding_key. The LocalCache checks every
// entry's checksum on read, so a damaged one is a miss.
class StoredChunkEncodings final : public ChunkEncodingCache {
 public:
  explicit StoredChunkEncodings(LocalCache& cache) : cache_(cache) {}
  std::optional<std::vector<uint8_t>> get(const ChunkKey& key) override;
  void put(const ChunkKey& key, std::span<const uint8_t> bytes) override;

 private:
  LocalCache& cache_;
};

}  // namespace kiln
