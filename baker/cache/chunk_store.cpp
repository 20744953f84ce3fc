#include "baker/cache/chunk_store.h"

namespace kiln {

std::optional<std::vector<uint8_t>> StoredChunkEncodings::get(const ChunkKey& key) {
  return cache_.get("chunk", Hash128{key.hi, key.lo});
}

void StoredChunkEncodings::put(const ChunkKey& key, std::span<const uint8_t> bytes) {
  cache_.put("chunk", Hash128{key.hi, key.lo}, bytes);
}

}  // namespace kiln
