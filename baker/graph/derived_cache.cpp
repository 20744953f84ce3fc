#include "baker/graph/derived_cache.h"

#include <stdexcept>

namespace kiln {

std::shared_ptr<const void> DerivedCache::get(
    std::string_view key, const std::type_info& type,
    const std::function<std::shared_ptr<const void>()>& make) {
  std::shared_ptr<Entry> entry;
  {
    std::lock_guard lock(mutex_);
    auto it = entries_.find(key);
    if (it == entries_.end()) {
      it = entries_.emplace(std::string(key), std::make_shared<Entry>()).first;
      it->second->type = &type;
    } else if (*it->second->type != type) {
      throw std::logic_error("derived data '" + std::string(key) +
                             "' was asked for as two different types");
    }
    entry = it->second;
  }
  // The entry is held here, so clear() cannot free the flag under a waiter.
  tbb::collaborative_call_once(entry->once, [&] {
    std::shared_ptr<const void> made = make();
    if (!made) throw std::runtime_error("derived data '" + std::string(key) + "': made nothing");
    entry->value = std::move(made);
  });
  return entry->value;
}

void DerivedCache::clear() {
  std::map<std::string, std::shared_ptr<Entry>, std::less<>> dropped;
  {
    std::lock_guard lock(mutex_);
    dropped.swap(entries_);
  }
  // The objects (possibly large) are freed here, outside the lock.
}

}  // namespace kiln
