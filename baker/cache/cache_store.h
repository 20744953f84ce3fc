// What bakes keep results in: byte strings stored under (kind, key). The
// local cache on disk is one (local_cache.h); a local cache in front of a
// shared remote one is another (remote_cache.h).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "baker/graph/hash.h"

namespace kiln {

// Implementations are safe for concurrent use by several threads, and never
// fail a bake: storage problems are warnings and misses, not exceptions
// (only a malformed kind, a caller's bug, throws std::invalid_argument).
class CacheStore {
 public:
  virtual ~CacheStore() = default;

  // Stores `bytes` under (kind, key), replacing any entry there. `kind` is 1
  // to 32 characters of a-z, 0-9, '_' and '-'. Returns whether the entry was
  // stored (where it is meant to be kept first: on this machine).
  virtual bool put(std::string_view kind, const Hash128& key, std::span<const uint8_t> bytes) = 0;

  // The bytes stored under (kind, key), or empty on a miss; damaged entries
  // are misses and warnings.
  virtual std::optional<std::vector<uint8_t>> get(std::string_view kind, const Hash128& key) = 0;

  // The file on this machine that holds (kind, key), for messages about it.
  virtual std::filesystem::path entry_path(std::string_view kind, const Hash128& key) const = 0;
};

}  // namespace kiln
