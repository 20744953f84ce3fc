#include "baker/cache/chunk_store.h"

namespace kiln {

std::optional<std::vector<uint8_t>> StoredChunkEncodings::get(const ChunkKey& key) {
  return cache_.get("chunk", Hash128{key.hi, key.lo});
}

void StoredChunkEncodings::put(const ChunkKey& key, std::span<const uint8_t> bytes) {
  cache_.put("chunk", Hash128{key.hi, key.lo}, bytes);
}

std::optional<std::vector<uint8_t>> BakeChunkEncodings::get(const ChunkKey& key) {
  {
    std::lock_guard lock(mutex_);
    auto it = entries_.find(id(key));
    if (it != entries_.end()) {
      own_hits_ += it->second.own;
      return it->second.bytes;
    }
  }
  if (!next_) return std::nullopt;
  std::optional<std::vector<uint8_t>> bytes = next_->get(key);
  if (bytes) {
    std::lock_guard lock(mutex_);
    entries_.try_emplace(id(key), Entry{*bytes, false});
  }
  return bytes;
}

void BakeChunkEncodings::put(const ChunkKey& key, std::span<const uint8_t> bytes) {
  {
    std::lock_guard lock(mutex_);
    entries_.insert_or_assign(id(key), Entry{{bytes.begin(), bytes.end()}, true});
  }
  if (next_) next_->put(key, bytes);
}

}  // namespace kiln
