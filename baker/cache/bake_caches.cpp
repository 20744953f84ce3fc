#include "baker/cache/bake_caches.h"

#include <stdexcept>

#include "baker/cache/local_cache.h"
#include "baker/cache/remote_cache.h"
#include "baker/cache/result_store.h"

namespace kiln {

BakeCaches::BakeCaches(const CacheSettings& s, std::function<void(const std::string&)> warn) {
  if (!s.enabled) return;
  local_ = std::make_unique<LocalCache>(s.dir.empty() ? default_cache_dir() : s.dir,
                                        kDefaultCacheMaxBytes, warn);
  store_ = local_.get();
  if (!s.remote.empty()) {
    std::string why;
    std::optional<RemoteUrl> url = parse_remote_url(s.remote, why);
    if (!url) throw std::invalid_argument("--remote-cache " + s.remote + ": " + why);
    RemoteOptions ro;
    ro.read_only = s.remote_read_only;
    remote_ = std::make_unique<RemoteCache>(*url, ro, warn);
    tiered_ = std::make_unique<TieredCache>(*local_, *remote_);
    store_ = tiered_.get();
  }
  results_ = std::make_unique<StoredResults>(*store_, false, warn);
}

BakeCaches::~BakeCaches() = default;

ResultCache* BakeCaches::results() const {
  return results_.get();
}

}  // namespace kiln
