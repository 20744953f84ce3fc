// Op results kept in the on-disk cache, for the evaluator (ResultCache).
#pragma once

#include <optional>

#include "baker/cache/local_cache.h"
#include "baker/graph/evaluator.h"

namespace kiln {

// The evaluator's ResultCache over a CacheStore: each result is stored under
// kind "value" and the op's content hash, as its log lines (JSON) followed by
// encode_value's bytes. An entry that does not decode is a miss and a
// warning; it is then overwritten by the op's new result.
class StoredResults final : public ResultCache {
 public:
  // `read_only`: looks results up but stores none (a job that may read a
  // shared cache but must not fill it).
  StoredResults(CacheStore& cache, bool read_only = false, LocalCache::WarningFn on_warning = {});

  std::optional<CachedResult> load(const Hash128& op_hash) override;
  void store(const Hash128& op_hash, const CachedResult& result) override;

 private:
  CacheStore& cache_;
  bool read_only_;
  LocalCache::WarningFn on_warning_;
};

// Whether `cache` holds an entry for the result of the op with this hash (by
// existence; a damaged entry still says yes).
bool has_stored_result(const LocalCache& cache, const Hash128& op_hash);

// Whether `store` gives an entry for that result; a remote cache behind a
// local one (TieredCache) copies it to the local one on the way.
bool fetch_stored_result(CacheStore& store, const Hash128& op_hash);

// The bytes StoredResults keeps for one result, and back (nullopt when they
// are not such bytes; `why` says what is wrong).
std::vector<uint8_t> encode_cached_result(const CachedResult& result);
std::optional<CachedResult> decode_cached_result(std::span<const uint8_t> bytes, std::string& why);

}  // namespace kiln
