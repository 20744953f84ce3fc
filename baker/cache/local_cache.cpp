#include "baker/cache/local_cache.h"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cstdlib>
#include <cstring>
#include <random>
#include <stdexcept>

#include <fmt/format.h>

#define XXH_INLINE_ALL
#include <xxhash.h>

namespace kiln {

namespace fs = std::filesystem;

namespace {

// Entry frame, little-endian: magic, format version, payload length, XXH3-64
// of the payload, then the payload.
constexpr char kMagic[4] = {'K', 'L', 'N', 'C'};
constexpr uint32_t kFormatVersion = 1;
constexpr size_t kHeaderSize = 24;
// Directory of this layout below the cache directory; a later layout takes
// another name and never reads these files.
constexpr const char* kLayoutDir = "v1";
constexpr std::string_view kTemporaryPrefix = ".tmp-";

void store_u32(uint8_t* p, uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = uint8_t(v >> (8 * i));
}
void store_u64(uint8_t* p, uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = uint8_t(v >> (8 * i));
}
uint32_t load_u32(const uint8_t* p) {
  uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= uint32_t(p[i]) << (8 * i);
  return v;
}
uint64_t load_u64(const uint8_t* p) {
  uint64_t v = 0;
  for (int i = 0; i < 8; ++i) v |= uint64_t(p[i]) << (8 * i);
  return v;
}

std::string errno_text(int e) {
  return std::strerror(e);
}

bool valid_kind(std::string_view kind) {
  if (kind.empty() || kind.size() > 32) return false;
  return std::all_of(kind.begin(), kind.end(), [](char c) {
    return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
  });
}

void check_kind(std::string_view kind) {
  if (!valid_kind(kind))
    throw std::invalid_argument("cache kind \"" + std::string(kind) +
                                "\": expected 1 to 32 characters of a-z, 0-9, '_' and '-'");
}

bool is_hex(std::string_view s) {
  return std::all_of(s.begin(), s.end(),
                     [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); });
}

// Reads up to `n` bytes at `offset`; fewer only at the end of the file.
// Returns -1 (errno set) on a read error.
ssize_t read_full(int fd, uint8_t* buf, size_t n, off_t offset) {
  size_t done = 0;
  while (done < n) {
    ssize_t r = ::pread(fd, buf + done, n - done, offset + off_t(done));
    if (r < 0) {
      if (errno == EINTR) continue;
      return -1;
    }
    if (r == 0) break;
    done += size_t(r);
  }
  return ssize_t(done);
}

bool write_full(int fd, const uint8_t* buf, size_t n) {
  size_t done = 0;
  while (done < n) {
    ssize_t w = ::write(fd, buf + done, n - done);
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    done += size_t(w);
  }
  return true;
}

// A name for a temporary file that no other writer uses: the pid tells
// processes apart, the random part processes in different pid namespaces
// sharing the directory (containers on one volume), the counter the puts of
// one process. O_EXCL catches whatever collision remains.
std::string temporary_name() {
  static const uint64_t random = [] {
    std::random_device rd;
    return (uint64_t(rd()) << 32) ^ rd();
  }();
  static std::atomic<uint64_t> counter{0};
  return fmt::format("{}{}-{:016x}-{}", kTemporaryPrefix, ::getpid(), random, counter++);
}

// The exclusive flock on <dir>/lock that prune and clear hold; released (by
// closing the file) on destruction.
class DirLock {
 public:
  DirLock() = default;
  DirLock(const DirLock&) = delete;
  DirLock& operator=(const DirLock&) = delete;
  ~DirLock() {
    if (fd_ >= 0) ::close(fd_);
  }

  // Takes the lock, waiting for it when `wait`. Returns 0, or the errno of
  // the failure (EWOULDBLOCK: another process holds it and !wait).
  int acquire(const fs::path& path, bool wait) {
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) return errno;
    int rc;
    do {
      rc = ::flock(fd_, LOCK_EX | (wait ? 0 : LOCK_NB));
    } while (rc != 0 && errno == EINTR);
    return rc == 0 ? 0 : errno;
  }

 private:
  int fd_ = -1;
};

// Calls `fn` with each entry of directory `dir`; nothing when it cannot be
// listed (missing, or removed while listing).
template <typename Fn>
void for_each_child(const fs::path& dir, Fn&& fn) {
  std::error_code ec;
  fs::directory_iterator it(dir, ec), end;
  for (; !ec && it != end; it.increment(ec)) fn(*it);
}

// Removals that failed, reported as one warning rather than one per file.
struct RemoveFailures {
  uint64_t count = 0;
  std::string first;
  void add(const fs::path& path, const std::error_code& ec) {
    if (count++ == 0) first = path.string() + ": " + ec.message();
  }
};

}  // namespace

struct LocalCache::Listing {
  struct Entry {
    fs::path path;
    std::string kind;
    uint64_t bytes = 0;
    fs::file_time_type mtime;
  };
  std::vector<Entry> entries;
  std::vector<fs::path> temporaries;
  uint64_t bytes = 0;
};

fs::path default_cache_dir() {
  const char* xdg = std::getenv("XDG_CACHE_HOME");
  if (xdg && *xdg && fs::path(xdg).is_absolute()) return fs::path(xdg) / "kiln";
  const char* home = std::getenv("HOME");
  if (home && *home) return fs::path(home) / ".cache" / "kiln";
  return {};
}

std::optional<uint64_t> parse_byte_size(std::string_view text) {
  size_t n = 0;
  while (n < text.size() && ((text[n] >= '0' && text[n] <= '9') || text[n] == '.')) ++n;
  std::string_view number = text.substr(0, n);
  std::string unit(text.substr(n));
  for (char& c : unit) c = char(std::tolower(static_cast<unsigned char>(c)));
  if (number.empty() || number.front() == '.' || number.back() == '.') return std::nullopt;
  int shift = -1;
  const char* units[] = {"", "k", "m", "g", "t"};
  for (int i = 0; i < 5; ++i) {
    std::string u = units[i];
    if (unit == u || unit == u + "b" || (i > 0 && unit == u + "ib")) shift = 10 * i;
  }
  if (shift < 0) return std::nullopt;
  constexpr uint64_t kMax = uint64_t(1) << 63;
  const char* first = number.data();
  const char* last = first + number.size();
  if (number.find('.') == std::string_view::npos) {
    uint64_t v = 0;
    auto [end, ec] = std::from_chars(first, last, v);
    if (ec != std::errc() || end != last || v >= (kMax >> shift)) return std::nullopt;
    return v << shift;
  }
  double v = 0;
  auto [end, ec] = std::from_chars(first, last, v);
  if (ec != std::errc() || end != last) return std::nullopt;
  double bytes = v * double(uint64_t(1) << shift);
  if (!(bytes < double(kMax))) return std::nullopt;
  return uint64_t(bytes);
}

std::string format_byte_size(uint64_t bytes) {
  if (bytes < 1024) return fmt::format("{} B", bytes);
  const char* units[] = {"KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  int i = 0;
  double v = double(bytes) / 1024;
  while (v >= 1024 && i < 5) {
    v /= 1024;
    ++i;
  }
  return fmt::format("{:.1f} {}", v, units[i]);
}

LocalCache::LocalCache(fs::path dir, uint64_t max_bytes, WarningFn on_warning)
    : dir_(std::move(dir)), max_bytes_(max_bytes), on_warning_(std::move(on_warning)) {
  // Entries must not land in whatever the working directory is.
  if (dir_.empty()) {
    writable_ = false;
    warn("no cache directory (neither XDG_CACHE_HOME nor HOME is set): nothing is cached");
  }
}

fs::path LocalCache::entry_path(std::string_view kind, const Hash128& key) const {
  check_kind(kind);
  std::string hex = key.hex();
  return dir_ / kLayoutDir / std::string(kind) / hex.substr(0, 2) / hex;
}

void LocalCache::warn(const std::string& message) const {
  if (!on_warning_) return;
  std::lock_guard<std::mutex> lock(warn_mutex_);
  on_warning_(message);
}

bool LocalCache::put(std::string_view kind, const Hash128& key, std::span<const uint8_t> bytes) {
  fs::path path = entry_path(kind, key);
  uint64_t file_bytes = kHeaderSize + bytes.size();
  if (file_bytes > evict_target() || !writable_.load()) return false;
  if (!write_entry(path, bytes)) return false;
  after_put(file_bytes);
  return true;
}

bool LocalCache::write_entry(const fs::path& path, std::span<const uint8_t> bytes) {
  uint8_t header[kHeaderSize];
  std::memcpy(header, kMagic, 4);
  store_u32(header + 4, kFormatVersion);
  store_u64(header + 8, bytes.size());
  store_u64(header + 16, XXH3_64bits(bytes.data(), bytes.size()));

  // A clear or prune of another process may remove the entry's directory
  // between our creating it and writing into it: then once more.
  std::string failure;
  for (int attempt = 0; attempt < 2; ++attempt) {
    std::error_code ec;
    fs::create_directories(path.parent_path(), ec);
    if (ec) {
      failure = path.parent_path().string() + ": cannot create directory: " + ec.message();
      break;
    }
    fs::path tmp = path.parent_path() / temporary_name();
    int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0) {
      int e = errno;
      failure = tmp.string() + ": cannot create: " + errno_text(e);
      if (e == ENOENT || e == EEXIST) continue;
      break;
    }
    bool written =
        write_full(fd, header, kHeaderSize) && write_full(fd, bytes.data(), bytes.size());
    int e = written ? 0 : errno;
    if (::close(fd) != 0 && written) {
      written = false;
      e = errno;
    }
    if (!written) {
      ::unlink(tmp.c_str());
      failure = tmp.string() + ": cannot write: " + errno_text(e);
      break;
    }
    if (::rename(tmp.c_str(), path.c_str()) != 0) {
      e = errno;
      ::unlink(tmp.c_str());
      failure = path.string() + ": cannot rename into place: " + errno_text(e);
      if (e == ENOENT) continue;
      break;
    }
    return true;
  }
  if (writable_.exchange(false))
    warn(
        fmt::format("{}; the cache in {} stores nothing more in this run", failure, dir_.string()));
  return false;
}

void LocalCache::after_put(uint64_t file_bytes) {
  bool over = false;
  {
    std::lock_guard<std::mutex> lock(usage_mutex_);
    if (!usage_known_) {
      // The scan sees the entry just written.
      usage_bytes_ = list(false, nullptr).bytes;
      usage_known_ = true;
    } else {
      usage_bytes_ += file_bytes;
    }
    put_since_scan_ += file_bytes;
    over = usage_bytes_ > max_bytes_;
  }
  if (!over) return;
  // Wanted before trying: either this thread gets to prune, or the one that
  // holds prune_mutex_ sees the wish after it lets go and prunes again.
  prune_wanted_ = true;
  while (prune_wanted_.exchange(false))
    if (!prune_locked(evict_target(), false)) return;
}

uint64_t LocalCache::evict_target() const {
  // Without overflow for any max_bytes.
  return max_bytes_ / 100 * kCacheEvictPercent + max_bytes_ % 100 * kCacheEvictPercent / 100;
}

std::optional<std::vector<uint8_t>> LocalCache::get(std::string_view kind, const Hash128& key) {
  fs::path path = entry_path(kind, key);
  if (dir_.empty()) return std::nullopt;
  int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    int e = errno;
    // ENOTDIR: the cache directory is under a file, so nothing is cached.
    if (e != ENOENT && e != ENOTDIR)
      warn(fmt::format("{}: cannot read cache entry: {}", path.string(), errno_text(e)));
    return std::nullopt;
  }
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    int e = errno;
    ::close(fd);
    warn(fmt::format("{}: cannot read cache entry: {}", path.string(), errno_text(e)));
    return std::nullopt;
  }
  uint64_t size = uint64_t(st.st_size);
  uint8_t header[kHeaderSize];
  ssize_t got = size < kHeaderSize ? 0 : read_full(fd, header, kHeaderSize, 0);
  if (got < 0) {
    int e = errno;
    ::close(fd);
    warn(fmt::format("{}: cannot read cache entry: {}", path.string(), errno_text(e)));
    return std::nullopt;
  }
  if (size < kHeaderSize || size_t(got) < kHeaderSize) {
    remove_damaged(
        path, fd,
        fmt::format("truncated: {} bytes, shorter than the {}-byte header", size, kHeaderSize));
    return std::nullopt;
  }
  if (std::memcmp(header, kMagic, 4) != 0) {
    remove_damaged(path, fd, "not a kiln cache entry (bad magic)");
    return std::nullopt;
  }
  if (uint32_t version = load_u32(header + 4); version != kFormatVersion) {
    remove_damaged(path, fd, fmt::format("unknown format version {}", version));
    return std::nullopt;
  }
  uint64_t length = load_u64(header + 8);
  uint64_t stored = size - kHeaderSize;
  if (stored < length) {
    remove_damaged(path, fd, fmt::format("truncated: {} of {} payload bytes", stored, length));
    return std::nullopt;
  }
  if (stored > length) {
    remove_damaged(path, fd,
                   fmt::format("{} bytes after the {}-byte payload", stored - length, length));
    return std::nullopt;
  }
  std::vector<uint8_t> payload(length);
  got = read_full(fd, payload.data(), length, kHeaderSize);
  if (got < 0) {
    int e = errno;
    ::close(fd);
    warn(fmt::format("{}: cannot read cache entry: {}", path.string(), errno_text(e)));
    return std::nullopt;
  }
  if (uint64_t(got) < length) {
    remove_damaged(path, fd, fmt::format("truncated: {} of {} payload bytes", got, length));
    return std::nullopt;
  }
  if (XXH3_64bits(payload.data(), payload.size()) != load_u64(header + 16)) {
    remove_damaged(path, fd, "payload checksum mismatch");
    return std::nullopt;
  }
  // A use for eviction. Failure (a read-only cache) costs only LRU accuracy.
  ::futimens(fd, nullptr);
  ::close(fd);
  return payload;
}

void LocalCache::remove_damaged(const fs::path& path, int fd, const std::string& why) {
  // Remove only the file that was read: a writer may have renamed a good
  // entry over it meanwhile.
  struct stat read_st {
  }, now_st{};
  bool same = ::fstat(fd, &read_st) == 0 && ::stat(path.c_str(), &now_st) == 0 &&
              read_st.st_dev == now_st.st_dev && read_st.st_ino == now_st.st_ino;
  ::close(fd);
  std::string outcome = "removed";
  if (!same)
    outcome = "already replaced";
  else if (::unlink(path.c_str()) != 0 && errno != ENOENT)
    outcome = "cannot remove it: " + errno_text(errno);
  warn(fmt::format("{}: damaged cache entry, {}; {}", path.string(), why, outcome));
}

bool LocalCache::contains(std::string_view kind, const Hash128& key) const {
  fs::path path = entry_path(kind, key);
  struct stat st {};
  return !dir_.empty() && ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

LocalCache::Listing LocalCache::list(bool remove_stale_temporaries, CacheRemoved* removed) const {
  Listing out;
  if (dir_.empty()) return out;
  auto stale_before = fs::file_time_type::clock::now() - kStaleTemporaryAge;
  for_each_child(dir_ / kLayoutDir, [&](const fs::directory_entry& k) {
    std::string kind = k.path().filename().string();
    std::error_code ec;
    if (!valid_kind(kind) || !k.is_directory(ec)) return;
    for_each_child(k.path(), [&](const fs::directory_entry& b) {
      std::string bucket = b.path().filename().string();
      std::error_code ec;
      if (bucket.size() != 2 || !is_hex(bucket) || !b.is_directory(ec)) return;
      for_each_child(b.path(), [&](const fs::directory_entry& f) {
        std::string name = f.path().filename().string();
        std::error_code ec;
        if (!fs::is_regular_file(f.symlink_status(ec))) return;
        // Entries may vanish under the scan (another process pruning): skip them.
        fs::file_time_type mtime = f.last_write_time(ec);
        if (ec) return;
        if (name.starts_with(kTemporaryPrefix)) {
          if (remove_stale_temporaries && mtime < stale_before) {
            if (fs::remove(f.path(), ec) && removed) ++removed->temporaries;
          } else {
            out.temporaries.push_back(f.path());
          }
          return;
        }
        if (name.size() != 32 || !is_hex(name) || !name.starts_with(bucket)) return;
        uint64_t bytes = f.file_size(ec);
        if (ec) return;
        out.entries.push_back({f.path(), kind, bytes, mtime});
        out.bytes += bytes;
      });
    });
  });
  return out;
}

std::optional<CacheRemoved> LocalCache::prune_locked(uint64_t max_bytes, bool wait) {
  std::unique_lock<std::mutex> in_process(prune_mutex_, std::defer_lock);
  if (wait)
    in_process.lock();
  else if (!in_process.try_lock())
    return std::nullopt;
  std::error_code ec;
  if (dir_.empty() || !fs::is_directory(dir_, ec)) return CacheRemoved{};
  DirLock lock;
  if (int e = lock.acquire(dir_ / "lock", wait); e != 0) {
    if (e != EWOULDBLOCK)
      warn(fmt::format("{}: cannot lock the cache: {}", (dir_ / "lock").string(), errno_text(e)));
    return std::nullopt;
  }
  CacheRemoved removed;
  {
    std::lock_guard<std::mutex> usage(usage_mutex_);
    put_since_scan_ = 0;
  }
  Listing l = list(true, &removed);
  uint64_t total = l.bytes;
  if (total > max_bytes) {
    std::sort(l.entries.begin(), l.entries.end(), [](const auto& a, const auto& b) {
      return a.mtime != b.mtime ? a.mtime < b.mtime : a.path < b.path;
    });
    RemoveFailures failures;
    for (const Listing::Entry& e : l.entries) {
      if (total <= max_bytes) break;
      if (fs::remove(e.path, ec)) {
        ++removed.entries;
        removed.bytes += e.bytes;
        total -= e.bytes;
      } else if (ec) {
        failures.add(e.path, ec);
      } else {
        total -= e.bytes;  // removed by someone else meanwhile
      }
    }
    if (failures.count > 0)
      warn(fmt::format("{}: cannot remove {} cache entr{}, first {}", dir_.string(), failures.count,
                       failures.count == 1 ? "y" : "ies", failures.first));
  }
  std::lock_guard<std::mutex> usage(usage_mutex_);
  usage_known_ = true;
  // What the scan missed may be counted twice: an estimate on the high side
  // only prunes a little early.
  usage_bytes_ = total + put_since_scan_;
  // Puts during the scan may have filled it again; entries that cannot be
  // removed alone must not make the pruning thread loop.
  if (put_since_scan_ > 0 && usage_bytes_ > max_bytes_) prune_wanted_ = true;
  return removed;
}

CacheRemoved LocalCache::prune(uint64_t max_bytes) {
  return prune_locked(max_bytes, true).value_or(CacheRemoved{});
}

CacheRemoved LocalCache::clear() {
  std::lock_guard<std::mutex> in_process(prune_mutex_);
  std::error_code ec;
  if (dir_.empty() || !fs::is_directory(dir_, ec)) return {};
  DirLock lock;
  if (int e = lock.acquire(dir_ / "lock", true); e != 0) {
    warn(fmt::format("{}: cannot lock the cache: {}", (dir_ / "lock").string(), errno_text(e)));
    return {};
  }
  CacheRemoved removed;
  Listing l = list(false, nullptr);
  RemoveFailures failures;
  uint64_t left = 0;
  for (const Listing::Entry& e : l.entries) {
    if (fs::remove(e.path, ec)) {
      ++removed.entries;
      removed.bytes += e.bytes;
    } else if (ec) {
      failures.add(e.path, ec);
      left += e.bytes;
    }
  }
  for (const fs::path& t : l.temporaries)
    if (fs::remove(t, ec)) ++removed.temporaries;
  if (failures.count > 0) {
    warn(fmt::format("{}: cannot remove {} cache entr{}, first {}", dir_.string(), failures.count,
                     failures.count == 1 ? "y" : "ies", failures.first));
  } else {
    // The now empty kind and bucket directories, and files that are no entry.
    fs::remove_all(dir_ / kLayoutDir, ec);
  }
  std::lock_guard<std::mutex> usage(usage_mutex_);
  usage_known_ = true;
  usage_bytes_ = left;
  return removed;
}

CacheStats LocalCache::stats() const {
  CacheStats s;
  for (const Listing::Entry& e : list(false, nullptr).entries) {
    ++s.entries;
    s.bytes += e.bytes;
    CacheUsage& k = s.kinds[e.kind];
    ++k.entries;
    k.bytes += e.bytes;
    if (!s.oldest || e.mtime < *s.oldest) s.oldest = e.mtime;
    if (!s.newest || e.mtime > *s.newest) s.newest = e.mtime;
  }
  return s;
}

}  // namespace kiln
