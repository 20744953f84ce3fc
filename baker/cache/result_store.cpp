#include "baker/cache/result_store.h"

#include <string>

#include <nlohmann/json.hpp>

#include "baker/cache/json_head.h"
#include "baker/cache/value_codec.h"

namespace kiln {

namespace {

constexpr const char* kKind = "value";

// The entry's key: the op hash and the codec version, so that another
// encoding is a plain miss rather than a damaged entry.
Hash128 entry_key(const Hash128& op_hash) {
  Hasher h;
  h.add(op_hash);
  h.add(uint64_t(kValueCodecVersion));
  return h.finish();
}

}  // namespace

bool has_stored_result(const LocalCache& cache, const Hash128& op_hash) {
  return cache.contains(kKind, entry_key(op_hash));
}

bool fetch_stored_result(CacheStore& store, const Hash128& op_hash) {
  return store.get(kKind, entry_key(op_hash)).has_value();
}

std::vector<uint8_t> encode_cached_result(const CachedResult& result) {
  nlohmann::json log = nlohmann::json::array();
  for (const OpLogLine& l : result.log) log.push_back({l.param, l.message});
  const std::vector<uint8_t> value = encode_value(result.value);
  std::vector<uint8_t> out = begin_json_headed(log, value.size());
  out.insert(out.end(), value.begin(), value.end());
  return out;
}

std::optional<CachedResult> decode_cached_result(std::span<const uint8_t> bytes, std::string& why) {
  std::optional<JsonHeaded> entry = split_json_headed(bytes, why);
  if (!entry) return std::nullopt;
  CachedResult r;
  try {
    for (const nlohmann::json& l : entry->head) r.log.push_back({l.at(0), l.at(1)});
    r.value = decode_value(entry->rest);
  } catch (const std::exception& e) {
    why = e.what();
    return std::nullopt;
  }
  return r;
}

StoredResults::StoredResults(CacheStore& cache, bool read_only, LocalCache::WarningFn on_warning)
    : cache_(cache), read_only_(read_only), on_warning_(std::move(on_warning)) {}

std::optional<CachedResult> StoredResults::load(const Hash128& op_hash) {
  const Hash128 key = entry_key(op_hash);
  std::optional<std::vector<uint8_t>> bytes = cache_.get(kKind, key);
  if (!bytes) return std::nullopt;
  std::string why;
  std::optional<CachedResult> r = decode_cached_result(*bytes, why);
  if (!r && on_warning_)
    on_warning_("cache entry " + cache_.entry_path(kKind, key).string() +
                " is not a result this kiln reads (" + why + "); the op runs again");
  return r;
}

void StoredResults::store(const Hash128& op_hash, const CachedResult& result) {
  if (read_only_) return;
  // A result the entry format cannot hold (over kMaxValuePayload) is simply
  // not cached: the cache never fails a bake.
  std::vector<uint8_t> bytes;
  try {
    bytes = encode_cached_result(result);
  } catch (const std::exception& e) {
    if (on_warning_) on_warning_(std::string("an op result is not cached: ") + e.what());
    return;
  }
  cache_.put(kKind, entry_key(op_hash), bytes);
}

}  // namespace kiln
