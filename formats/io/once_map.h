// A map whose values are each made once, by the first caller of their key,
// while later callers of that key wait: for results several threads may ask
// for at once (a texture's PNG, its pack chunk data) and that should be
// computed only once.
#pragma once

#include <map>
#include <memory>
#include <mutex>

namespace kiln {

template <class Key, class Value>
class OnceMap {
 public:
  // The value of `key`, made by `make()` (returning a Value) on first use.
  // `make` must not ask this map for the same key.
  template <class Make>
  Value& get(const Key& key, Make&& make) {
    Entry* e;
    {
      std::lock_guard lock(mutex_);
      std::unique_ptr<Entry>& slot = entries_[key];
      if (!slot) slot = std::make_unique<Entry>();
      e = slot.get();
    }
    std::call_once(e->once, [&] { e->value = make(); });
    return e->value;
  }

 private:
  struct Entry {
    std::once_flag once;
    Value value;
  };
  std::mutex mutex_;
  std::map<Key, std::unique_ptr<Entry>> entries_;
};

}  // namespace kiln
