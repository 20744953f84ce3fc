// The caches a run of kiln opens, from the settings every front end takes
// the same way (`kiln bake`, `watch`, `explain` and `serve`: --cache-dir,
// --no-cache, --remote-cache, --remote-cache-readonly).
#pragma once

#include <filesystem>
#include <functional>
#include <memory>
#include <string>

namespace kiln {

class CacheStore;
class LocalCache;
class RemoteCache;
class ResultCache;
class StoredResults;
class TieredCache;

struct CacheSettings {
  bool enabled = true;        // false: --no-cache
  std::filesystem::path dir;  // empty: default_cache_dir()
  std::string remote;         // http://HOST[:PORT][/PREFIX]; empty: none
  bool remote_read_only = false;
};

// Settings with the cache off.
inline CacheSettings no_cache() {
  CacheSettings s;
  s.enabled = false;
  return s;
}

// The local cache, the remote one behind it when asked for, and op results
// kept in them: one per run, shared by its bakes. Their problems are warnings
// through `warn`, never failures.
class BakeCaches {
 public:
  // Throws std::invalid_argument naming the URL when `remote` does not parse.
  BakeCaches(const CacheSettings& settings, std::function<void(const std::string&)> warn);
  ~BakeCaches();

  BakeCaches(const BakeCaches&) = delete;
  BakeCaches& operator=(const BakeCaches&) = delete;

  // Each null when the cache is off (and remote() without a remote cache).
  CacheStore* store() const { return store_; }
  ResultCache* results() const;
  LocalCache* local() const { return local_.get(); }
  RemoteCache* remote() const { return remote_.get(); }

 private:
  std::unique_ptr<LocalCache> local_;
  std::unique_ptr<RemoteCache> remote_;
  std::unique_ptr<TieredCache> tiered_;
  std::unique_ptr<StoredResults> results_;
  CacheStore* store_ = nullptr;
};

}  // namespace kiln
