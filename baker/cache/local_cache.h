// The on-disk cache of bake results: opaque bytes stored under (kind, key),
// shared by every bake on this machine (layout and rules: docs/cache.md).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "baker/cache/cache_store.h"
#include "baker/graph/hash.h"

namespace kiln {

// Size bound of a cache unless told otherwise: 10 GiB.
inline constexpr uint64_t kDefaultCacheMaxBytes = uint64_t(10) << 30;

// When puts take the cache over its bound, least recently used entries are
// removed until it holds at most this percentage of it, so that the next few
// puts do not each trigger another pass.
inline constexpr uint64_t kCacheEvictPercent = 90;

// Temporary files older than this are left over from a writer that died, and
// prune removes them; younger ones may belong to a put in progress.
inline constexpr std::chrono::seconds kStaleTemporaryAge{3600};

// $XDG_CACHE_HOME/kiln when that variable holds an absolute path (the XDG
// rule: anything else is ignored), else $HOME/.cache/kiln. Empty when neither
// is set.
std::filesystem::path default_cache_dir();

// "500M", "10G", "1.5GiB", "4096" (bytes): a number with an optional unit B,
// K, M, G or T (powers of 1024; "KB", "KiB" and lower case mean the same).
// Empty when the text is not such a size or does not fit in 63 bits.
std::optional<uint64_t> parse_byte_size(std::string_view text);

// A size for people: "512 B", "3.4 MiB", "10.0 GiB" (powers of 1024).
std::string format_byte_size(uint64_t bytes);

// Entries and bytes, as stored on disk (framing included).
struct CacheUsage {
  uint64_t entries = 0;
  uint64_t bytes = 0;
  bool operator==(const CacheUsage&) const = default;
};

// What stats found: every entry, then the same per kind.
struct CacheStats {
  uint64_t entries = 0;
  uint64_t bytes = 0;
  std::map<std::string, CacheUsage> kinds;  // only kinds with entries
  // Last use (put or hit) of the least and most recently used entries;
  // empty when there is no entry.
  std::optional<std::filesystem::file_time_type> oldest;
  std::optional<std::filesystem::file_time_type> newest;
};

// What prune or clear removed.
struct CacheRemoved {
  uint64_t entries = 0;
  uint64_t bytes = 0;
  uint64_t temporaries = 0;  // leftovers of writers that died
};

// A content-addressed store of byte strings in a directory. Every file is
// framed (magic, version, length, XXH3-64 of the payload) and checked on read.
//
// Several threads may use one LocalCache, and several processes one
// directory, at once: entries appear by rename only, so a reader sees a whole
// entry or none; concurrent puts of one key are fine (the last rename wins;
// both hold the same bytes, the key being their content hash); prune and clear
// exclude each other through an flock on <dir>/lock; readers take no lock,
// and an entry removed under them is a miss.
//
// The cache must never fail a bake: no member throws on I/O problems (only
// on a malformed kind, a caller's bug). A directory that cannot be created or
// written costs one warning, at the first put that fails, and from then on
// puts store nothing; gets still find whatever valid entries it has (none,
// when it could not be created).
class LocalCache final : public CacheStore {
 public:
  using WarningFn = std::function<void(const std::string&)>;

  // A cache in `dir`, created at the first put. An empty `dir` (no
  // default_cache_dir) is a cache that stores nothing, with a warning. `on_warning` hears about
  // damaged entries and unusable directories, one line naming the file and
  // the problem; calls are serialised, from whichever thread used the cache.
  // Without it warnings are dropped.
  explicit LocalCache(std::filesystem::path dir, uint64_t max_bytes = kDefaultCacheMaxBytes,
                      WarningFn on_warning = {});

  LocalCache(const LocalCache&) = delete;
  LocalCache& operator=(const LocalCache&) = delete;

  // Stores `bytes` under (kind, key), replacing any entry there. `kind` is 1
  // to 32 characters of a-z, 0-9, '_' and '-' ("value", "output"); anything
  // else throws std::invalid_argument. The entry is written to a temporary
  // file beside its final name and renamed into place, so it is never seen
  // half-written. Afterwards, when the cache is over its bound, removes least
  // recently used entries down to kCacheEvictPercent of it (unless another
  // process is pruning right then). Returns false, storing nothing, when the
  // directory is unusable (see above) or the entry alone would be larger
  // than that target.
  bool put(std::string_view kind, const Hash128& key, std::span<const uint8_t> bytes) override;

  // The bytes stored under (kind, key), or empty on a miss. A damaged entry
  // (bad frame, checksum mismatch, truncated) is a miss too: it is reported
  // to on_warning and removed. A hit counts as a use: it refreshes the
  // entry's modification time, which eviction goes by.
  std::optional<std::vector<uint8_t>> get(std::string_view kind, const Hash128& key) override;

  // Whether an entry exists under (kind, key), by one stat: its content is
  // not checked (get may still miss) and this is not a use for eviction.
  bool contains(std::string_view kind, const Hash128& key) const;

  // Removes least recently used entries (oldest modification time first,
  // ties by path) until at most `max_bytes` remain, and temporaries older
  // than kStaleTemporaryAge. Waits for a prune or clear of another process
  // to finish first.
  CacheRemoved prune(uint64_t max_bytes);

  // Removes every entry, and every temporary file (a put in progress then
  // fails quietly or retries). Waits like prune.
  CacheRemoved clear();

  // Counts the entries on disk, by a scan of the directory (no entry read).
  CacheStats stats() const;

  // Where (kind, key) is stored: <dir>/v1/<kind>/<first 2 hex digits>/<hex>.
  // Throws std::invalid_argument on a malformed kind.
  std::filesystem::path entry_path(std::string_view kind, const Hash128& key) const override;

  // The directory given to the constructor.
  const std::filesystem::path& dir() const { return dir_; }

  // The bound that puts keep the cache under.
  uint64_t max_bytes() const { return max_bytes_; }

 private:
  struct Listing;
  Listing list(bool remove_stale_temporaries, CacheRemoved* removed) const;
  bool write_entry(const std::filesystem::path& path, std::span<const uint8_t> bytes);
  void after_put(uint64_t file_bytes);
  uint64_t evict_target() const;
  std::optional<CacheRemoved> prune_locked(uint64_t max_bytes, bool wait);
  void remove_damaged(const std::filesystem::path& path, int fd, const std::string& why);
  void warn(const std::string& message) const;

  std::filesystem::path dir_;
  uint64_t max_bytes_;
  WarningFn on_warning_;
  mutable std::mutex warn_mutex_;

  std::atomic<bool> writable_{true};
  // Running estimate of the bytes on disk: a scan at the first put, plus
  // every put since (and reset by each prune), so puts need not rescan.
  // Entries that other processes add are counted at the next prune.
  std::mutex usage_mutex_;
  bool usage_known_ = false;
  uint64_t usage_bytes_ = 0;
  // Bytes put since the running prune began its scan: the scan may have
  // missed them, so they are added to its total rather than lost.
  uint64_t put_since_scan_ = 0;
  // Held while this cache prunes or clears, so that the threads whose puts
  // find another already evicting skip at once; flock excludes the rest.
  std::mutex prune_mutex_;
  // Set by a put that found the cache over its size; the thread that prunes
  // looks again once it is done, so a put made while it pruned cannot leave
  // the cache over its size with nobody evicting.
  std::atomic<bool> prune_wanted_{false};
};

}  // namespace kiln
