// A ChunkEncodingCache in memory that counts what build_pack asks of it.
#pragma once

#include <map>
#include <mutex>
#include <utility>

#include "formats/pack/pack_writer.h"

namespace kiln::test {

class MemoryChunkCache final : public ChunkEncodingCache {
 public:
  std::optional<std::vector<uint8_t>> get(const ChunkKey& key) override {
    std::lock_guard lock(mutex_);
    ++gets;
    auto it = entries.find({key.hi, key.lo});
    if (it == entries.end()) return std::nullopt;
    ++hits;
    return it->second;
  }
  void put(const ChunkKey& key, std::span<const uint8_t> bytes) override {
    std::lock_guard lock(mutex_);
    ++puts;
    entries[{key.hi, key.lo}].assign(bytes.begin(), bytes.end());
  }

  std::map<std::pair<uint64_t, uint64_t>, std::vector<uint8_t>> entries;
  size_t gets = 0, hits = 0, puts = 0;

 private:
  std::mutex mutex_;
};

}  // namespace kiln::test
