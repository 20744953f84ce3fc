// Objects derived from one value (an Embree scene of a mesh, say), made once
// per key and shared by every caller, concurrent ones included.
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <typeinfo>

#include <tbb/collaborative_call_once.h>

namespace kiln {

class DerivedCache {
 public:
  // The object under `key`, made by `make` for the first caller; later and
  // concurrent callers get the same object. Callers that arrive while it is
  // being made wait by helping with make's TBB work, so make may run parallel
  // algorithms even when the waiting threads are themselves TBB tasks (a plain
  // mutex would deadlock when a waiter steals another caller's task). If make
  // throws (or returns null: std::runtime_error), the exception reaches the
  // caller that ran it and nothing is stored: the next caller, concurrent or
  // later, runs make again. Throws std::logic_error when `key` was made as
  // another type than `type`.
  std::shared_ptr<const void> get(std::string_view key, const std::type_info& type,
                                  const std::function<std::shared_ptr<const void>()>& make);

  // Drops the cache's references to every object (callers holding one keep
  // it alive). Calls of get that are still running keep their entry.
  void clear();

 private:
  struct Entry {
    tbb::collaborative_once_flag once;
    const std::type_info* type = nullptr;
    std::shared_ptr<const void> value;  // written once, inside `once`
  };
  // Guards the map only; never held while make runs.
  std::mutex mutex_;
  std::map<std::string, std::shared_ptr<Entry>, std::less<>> entries_;
};

}  // namespace kiln
