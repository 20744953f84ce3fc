// The on-disk cache store: framing, damage, eviction, concurrency, errors.
#include <fcntl.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <future>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "baker/cache/local_cache.h"
#include "support/temp_dir.h"
#include "support/unprivileged.h"

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using kiln::CacheRemoved;
using kiln::CacheStats;
using kiln::CacheUsage;
using kiln::Hash128;
using kiln::LocalCache;

constexpr uint64_t kHeader = 24;

Hash128 key(uint64_t i) {
  kiln::Hasher h;
  h.add(i);
  return h.finish();
}

std::vector<uint8_t> bytes_of(uint64_t seed, size_t n) {
  std::vector<uint8_t> v(n);
  uint64_t x = seed * 0x9E3779B97F4A7C15ull + 1;
  for (auto& b : v) {
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    b = uint8_t(x);
  }
  return v;
}

// Records warnings; the cache serialises its calls.
struct Warnings {
  std::vector<std::string> lines;
  LocalCache::WarningFn fn() {
    return [this](const std::string& m) { lines.push_back(m); };
  }
};

fs::file_time_type minutes_ago(int m) {
  return fs::file_time_type::clock::now() - std::chrono::minutes(m);
}

TEST(LocalCache, PutThenGetRoundTripsUnderTheDocumentedPath) {
  kiln::test::TempDir tmp;
  Warnings w;
  LocalCache cache(tmp.path() / "c", kiln::kDefaultCacheMaxBytes, w.fn());
  auto data = bytes_of(1, 1000);
  ASSERT_TRUE(cache.put("value", key(1), data));
  EXPECT_EQ(cache.get("value", key(1)), data);
  std::string hex = key(1).hex();
  fs::path expected = tmp.path() / "c" / "v1" / "value" / hex.substr(0, 2) / hex;
  EXPECT_EQ(cache.entry_path("value", key(1)), expected);
  EXPECT_TRUE(fs::is_regular_file(expected));
  EXPECT_EQ(fs::file_size(expected), kHeader + data.size());
  // An empty payload is a hit, not a miss.
  ASSERT_TRUE(cache.put("output", key(2), {}));
  auto empty = cache.get("output", key(2));
  ASSERT_TRUE(empty.has_value());
  EXPECT_TRUE(empty->empty());
  // Replacing an entry.
  auto other = bytes_of(3, 10);
  ASSERT_TRUE(cache.put("value", key(1), other));
  EXPECT_EQ(cache.get("value", key(1)), other);
  EXPECT_TRUE(w.lines.empty());
}

TEST(LocalCache, ContainsSeesEntriesPerKind) {
  kiln::test::TempDir tmp;
  LocalCache cache(tmp.path());
  EXPECT_FALSE(cache.contains("value", key(1)));
  ASSERT_TRUE(cache.put("value", key(1), bytes_of(1, 5)));
  EXPECT_TRUE(cache.contains("value", key(1)));
  EXPECT_FALSE(cache.contains("output", key(1)));
  EXPECT_FALSE(cache.contains("value", key(2)));
}

TEST(LocalCache, MissIsSilent) {
  kiln::test::TempDir tmp;
  Warnings w;
  LocalCache cache(tmp.path() / "never-created", kiln::kDefaultCacheMaxBytes, w.fn());
  EXPECT_FALSE(cache.get("value", key(1)).has_value());
  EXPECT_FALSE(cache.contains("value", key(1)));
  EXPECT_EQ(cache.stats().entries, 0u);
  EXPECT_TRUE(w.lines.empty());
  EXPECT_FALSE(fs::exists(tmp.path() / "never-created")) << "reads create nothing";
}

TEST(LocalCache, MalformedKindIsACallersBug) {
  kiln::test::TempDir tmp;
  LocalCache cache(tmp.path());
  EXPECT_THROW(cache.put("", key(1), {}), std::invalid_argument);
  EXPECT_THROW(cache.put("../x", key(1), {}), std::invalid_argument);
  EXPECT_THROW(cache.get("Value", key(1)), std::invalid_argument);
  EXPECT_THROW(cache.contains(std::string(33, 'a'), key(1)), std::invalid_argument);
}

// Damages the entry of key(1) with `damage`, then expects a miss, one warning
// naming the file and containing `what`, and the file gone.
void expect_damage_detected(const std::function<void(const fs::path&)>& damage,
                            const std::string& what) {
  kiln::test::TempDir tmp;
  Warnings w;
  LocalCache cache(tmp.path(), kiln::kDefaultCacheMaxBytes, w.fn());
  ASSERT_TRUE(cache.put("value", key(1), bytes_of(1, 100)));
  fs::path p = cache.entry_path("value", key(1));
  damage(p);
  EXPECT_FALSE(cache.get("value", key(1)).has_value());
  ASSERT_EQ(w.lines.size(), 1u);
  EXPECT_NE(w.lines[0].find(p.string()), std::string::npos) << w.lines[0];
  EXPECT_NE(w.lines[0].find(what), std::string::npos) << w.lines[0];
  EXPECT_NE(w.lines[0].find("removed"), std::string::npos) << w.lines[0];
  EXPECT_FALSE(fs::exists(p));
  // Then a plain miss, and the key can be stored again.
  EXPECT_FALSE(cache.get("value", key(1)).has_value());
  EXPECT_EQ(w.lines.size(), 1u);
  ASSERT_TRUE(cache.put("value", key(1), bytes_of(1, 100)));
  EXPECT_EQ(cache.get("value", key(1)), bytes_of(1, 100));
}

void patch_byte(const fs::path& p, uint64_t offset) {
  std::fstream f(p, std::ios::in | std::ios::out | std::ios::binary);
  f.seekg(std::streamoff(offset));
  char c = 0;
  f.read(&c, 1);
  f.seekp(std::streamoff(offset));
  c = char(c ^ 0x40);
  f.write(&c, 1);
}

TEST(LocalCache, CorruptPayloadByteIsAMissWarnedAndRemoved) {
  expect_damage_detected([](const fs::path& p) { patch_byte(p, kHeader + 50); }, "checksum");
}

TEST(LocalCache, CorruptMagicIsAMissWarnedAndRemoved) {
  expect_damage_detected([](const fs::path& p) { patch_byte(p, 0); }, "bad magic");
}

TEST(LocalCache, CorruptLengthIsAMissWarnedAndRemoved) {
  // The top byte of the payload length: far more than the file holds.
  expect_damage_detected([](const fs::path& p) { patch_byte(p, 15); }, "truncated");
}

TEST(LocalCache, TruncatedPayloadIsAMissWarnedAndRemoved) {
  expect_damage_detected([](const fs::path& p) { fs::resize_file(p, kHeader + 10); },
                         "truncated: 10 of 100 payload bytes");
}

TEST(LocalCache, TruncatedHeaderIsAMissWarnedAndRemoved) {
  expect_damage_detected([](const fs::path& p) { fs::resize_file(p, 5); }, "truncated");
}

TEST(LocalCache, TrailingBytesAreDamage) {
  expect_damage_detected(
      [](const fs::path& p) { std::ofstream(p, std::ios::binary | std::ios::app) << "xyz"; },
      "3 bytes after the 100-byte payload");
}

TEST(LocalCache, HitRefreshesModificationTime) {
  kiln::test::TempDir tmp;
  LocalCache cache(tmp.path());
  ASSERT_TRUE(cache.put("value", key(1), bytes_of(1, 10)));
  fs::path p = cache.entry_path("value", key(1));
  fs::last_write_time(p, minutes_ago(120));
  ASSERT_TRUE(cache.contains("value", key(1)));
  EXPECT_LT(fs::last_write_time(p), minutes_ago(100)) << "contains is not a use";
  ASSERT_TRUE(cache.get("value", key(1)).has_value());
  EXPECT_GT(fs::last_write_time(p), minutes_ago(1));
}

TEST(LocalCache, PruneRemovesLeastRecentlyUsedFirst) {
  kiln::test::TempDir tmp;
  LocalCache cache(tmp.path());
  const uint64_t entry = kHeader + 100;
  for (uint64_t i = 0; i < 5; ++i) {
    ASSERT_TRUE(cache.put("value", key(i), bytes_of(i, 100)));
    fs::last_write_time(cache.entry_path("value", key(i)), minutes_ago(int(50 - i)));
  }
  // Entry 0 was put first but is the most recently used.
  ASSERT_TRUE(cache.get("value", key(0)).has_value());
  CacheRemoved r = cache.prune(3 * entry);
  EXPECT_EQ(r.entries, 2u);
  EXPECT_EQ(r.bytes, 2 * entry);
  EXPECT_TRUE(cache.contains("value", key(0)));
  EXPECT_FALSE(cache.contains("value", key(1)));
  EXPECT_FALSE(cache.contains("value", key(2)));
  EXPECT_TRUE(cache.contains("value", key(3)));
  EXPECT_TRUE(cache.contains("value", key(4)));
  EXPECT_EQ(cache.stats().bytes, 3 * entry);
  // A limit the cache is under removes nothing; 0 removes everything.
  EXPECT_EQ(cache.prune(3 * entry).entries, 0u);
  EXPECT_EQ(cache.prune(0).entries, 3u);
  EXPECT_EQ(cache.stats().entries, 0u);
}

TEST(LocalCache, PruneBreaksTiesByPath) {
  kiln::test::TempDir tmp;
  LocalCache cache(tmp.path());
  std::vector<fs::path> paths;
  auto t = minutes_ago(10);
  for (uint64_t i = 0; i < 6; ++i) {
    const char* kind = i % 2 ? "value" : "output";
    ASSERT_TRUE(cache.put(kind, key(i), bytes_of(i, 10)));
    paths.push_back(cache.entry_path(kind, key(i)));
    fs::last_write_time(paths.back(), t);
  }
  std::sort(paths.begin(), paths.end());
  EXPECT_EQ(cache.prune(2 * (kHeader + 10)).entries, 4u);
  for (size_t i = 0; i < paths.size(); ++i) EXPECT_EQ(fs::exists(paths[i]), i >= 4) << paths[i];
}

TEST(LocalCache, PutsEvictDownToNinetyPercentOfTheLimit) {
  kiln::test::TempDir tmp;
  const uint64_t entry = kHeader + 100;
  LocalCache cache(tmp.path(), 10 * entry);
  for (uint64_t i = 0; i < 10; ++i) {
    ASSERT_TRUE(cache.put("value", key(i), bytes_of(i, 100)));
    fs::last_write_time(cache.entry_path("value", key(i)), minutes_ago(int(50 - i)));
  }
  EXPECT_EQ(cache.stats().entries, 10u) << "exactly at the limit: nothing evicted";
  // Over the limit: down to 90% of it, oldest first.
  ASSERT_TRUE(cache.put("value", key(10), bytes_of(10, 100)));
  CacheStats s = cache.stats();
  EXPECT_EQ(s.entries, 9u);
  EXPECT_LE(s.bytes, 10 * entry * 9 / 10);
  EXPECT_FALSE(cache.contains("value", key(0)));
  EXPECT_FALSE(cache.contains("value", key(1)));
  for (uint64_t i = 2; i <= 10; ++i) EXPECT_TRUE(cache.contains("value", key(i))) << i;
  // The bound holds over many more puts.
  for (uint64_t i = 11; i < 60; ++i) {
    ASSERT_TRUE(cache.put("value", key(i), bytes_of(i, 100)));
    EXPECT_LE(cache.stats().bytes, 10 * entry);
  }
  EXPECT_TRUE(cache.contains("value", key(59)));
}

TEST(LocalCache, TheBoundCountsEntriesOfEarlierRuns) {
  kiln::test::TempDir tmp;
  const uint64_t entry = kHeader + 100;
  {
    LocalCache earlier(tmp.path());
    for (uint64_t i = 0; i < 10; ++i) ASSERT_TRUE(earlier.put("value", key(i), bytes_of(i, 100)));
  }
  LocalCache cache(tmp.path(), 10 * entry);
  ASSERT_TRUE(cache.put("value", key(10), bytes_of(10, 100)));
  EXPECT_EQ(cache.stats().entries, 9u);
}

TEST(LocalCache, EntryLargerThanTheEvictionTargetIsNotStored) {
  kiln::test::TempDir tmp;
  Warnings w;
  LocalCache cache(tmp.path(), 1000, w.fn());
  EXPECT_FALSE(cache.put("value", key(1), bytes_of(1, 900)));
  EXPECT_FALSE(cache.contains("value", key(1)));
  EXPECT_TRUE(cache.put("value", key(2), bytes_of(2, 800)));
  EXPECT_TRUE(w.lines.empty());
}

TEST(LocalCache, StatsCountEntriesBytesKindsAndTimes) {
  kiln::test::TempDir tmp;
  LocalCache cache(tmp.path());
  EXPECT_FALSE(cache.stats().oldest.has_value());
  ASSERT_TRUE(cache.put("value", key(1), bytes_of(1, 10)));
  ASSERT_TRUE(cache.put("value", key(2), bytes_of(2, 20)));
  ASSERT_TRUE(cache.put("manifest", key(3), bytes_of(3, 5)));
  auto old = minutes_ago(30), mid = minutes_ago(20), recent = minutes_ago(10);
  fs::last_write_time(cache.entry_path("value", key(1)), mid);
  fs::last_write_time(cache.entry_path("value", key(2)), recent);
  fs::last_write_time(cache.entry_path("manifest", key(3)), old);
  // Not entries: files of other names, kinds and buckets.
  tmp.write("v1/value/zz/notes.txt", "x");
  tmp.write("v1/Bad Kind/00/00000000000000000000000000000000", "x");
  tmp.write("elsewhere.txt", "x");
  CacheStats s = cache.stats();
  EXPECT_EQ(s.entries, 3u);
  EXPECT_EQ(s.bytes, 3 * kHeader + 35);
  ASSERT_EQ(s.kinds.size(), 2u);
  EXPECT_EQ(s.kinds["value"], (CacheUsage{2, 2 * kHeader + 30}));
  EXPECT_EQ(s.kinds["manifest"], (CacheUsage{1, kHeader + 5}));
  ASSERT_TRUE(s.oldest && s.newest);
  EXPECT_EQ(*s.oldest, old);
  EXPECT_EQ(*s.newest, recent);
}

TEST(LocalCache, ClearRemovesEverything) {
  kiln::test::TempDir tmp;
  LocalCache cache(tmp.path());
  for (uint64_t i = 0; i < 4; ++i)
    ASSERT_TRUE(cache.put(i % 2 ? "value" : "output", key(i), bytes_of(i, 50)));
  tmp.write("v1/value/00/.tmp-1-0000000000000000-0", "partial");
  CacheRemoved r = cache.clear();
  EXPECT_EQ(r.entries, 4u);
  EXPECT_EQ(r.bytes, 4 * (kHeader + 50));
  EXPECT_EQ(r.temporaries, 1u);
  EXPECT_EQ(cache.stats().entries, 0u);
  EXPECT_FALSE(fs::exists(tmp.path() / "v1"));
  EXPECT_FALSE(cache.get("value", key(1)).has_value());
  // Still usable.
  ASSERT_TRUE(cache.put("value", key(1), bytes_of(1, 50)));
  EXPECT_EQ(cache.get("value", key(1)), bytes_of(1, 50));
}

TEST(LocalCache, TemporariesAreNeverEntriesAndStaleOnesArePruned) {
  kiln::test::TempDir tmp;
  Warnings w;
  LocalCache cache(tmp.path(), kiln::kDefaultCacheMaxBytes, w.fn());
  ASSERT_TRUE(cache.put("value", key(1), bytes_of(1, 10)));
  fs::path bucket = cache.entry_path("value", key(1)).parent_path();
  // Puts leave no temporary behind.
  for (const auto& e : fs::directory_iterator(bucket)) EXPECT_EQ(e.path().filename(), key(1).hex());
  fs::path fresh = bucket / ".tmp-7-00000000000000ab-3";
  fs::path stale = bucket / ".tmp-7-00000000000000ab-4";
  std::ofstream(fresh) << "half";
  std::ofstream(stale) << "half";
  fs::last_write_time(stale, minutes_ago(61));
  EXPECT_EQ(cache.stats().entries, 1u);
  CacheRemoved r = cache.prune(kiln::kDefaultCacheMaxBytes);
  EXPECT_EQ(r.entries, 0u);
  EXPECT_EQ(r.temporaries, 1u);
  EXPECT_TRUE(fs::exists(fresh)) << "may be a put in progress";
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(w.lines.empty());
}

TEST(LocalCache, UnusableDirectoryWarnsOnceAndStoresNothing) {
  kiln::test::TempDir tmp;
  fs::path file = tmp.write("file", "not a directory");
  Warnings w;
  LocalCache cache(file / "cache", kiln::kDefaultCacheMaxBytes, w.fn());
  EXPECT_FALSE(cache.put("value", key(1), bytes_of(1, 10)));
  ASSERT_EQ(w.lines.size(), 1u);
  EXPECT_NE(w.lines[0].find((file / "cache").string()), std::string::npos) << w.lines[0];
  EXPECT_NE(w.lines[0].find("stores nothing"), std::string::npos) << w.lines[0];
  EXPECT_FALSE(cache.put("value", key(2), bytes_of(2, 10)));
  EXPECT_EQ(w.lines.size(), 1u) << "one warning, not one per put";
  EXPECT_FALSE(cache.get("value", key(1)).has_value());
  EXPECT_FALSE(cache.contains("value", key(1)));
  EXPECT_EQ(cache.stats().entries, 0u);
  EXPECT_EQ(cache.prune(0).entries, 0u);
  EXPECT_EQ(cache.clear().entries, 0u);
  EXPECT_EQ(w.lines.size(), 1u);
}

TEST(LocalCache, EmptyDirectoryStoresNothingAnywhere) {
  kiln::test::TempDir tmp;
  fs::path cwd = fs::current_path();
  fs::current_path(tmp.path());
  Warnings w;
  LocalCache cache("", kiln::kDefaultCacheMaxBytes, w.fn());
  ASSERT_EQ(w.lines.size(), 1u);
  EXPECT_NE(w.lines[0].find("no cache directory"), std::string::npos) << w.lines[0];
  EXPECT_FALSE(cache.put("value", key(1), bytes_of(1, 10)));
  EXPECT_FALSE(cache.get("value", key(1)).has_value());
  EXPECT_FALSE(cache.contains("value", key(1)));
  EXPECT_EQ(cache.stats().entries, 0u);
  EXPECT_EQ(cache.clear().entries, 0u);
  EXPECT_EQ(w.lines.size(), 1u);
  EXPECT_TRUE(fs::is_empty(tmp.path()));
  fs::current_path(cwd);
}

TEST(LocalCache, ReadOnlyDirectoryStillServesItsEntries) {
  kiln::test::TempDir tmp;
  {
    LocalCache writer(tmp.path() / "c");
    ASSERT_TRUE(writer.put("value", key(1), bytes_of(1, 10)));
  }
  std::vector<fs::path> dirs;
  for (const auto& e : fs::recursive_directory_iterator(tmp.path() / "c"))
    if (e.is_directory()) dirs.push_back(e.path());
  dirs.push_back(tmp.path() / "c");
  for (const auto& d : dirs) fs::permissions(d, fs::perms::owner_write, fs::perm_options::remove);
  // Root writes through missing write bits, so the reading cache runs where
  // they hold (as nobody under root, who may read and search the folders).
  const std::string failure = kiln::test::run_unprivileged([&]() -> std::string {
    Warnings w;
    LocalCache cache(tmp.path() / "c", kiln::kDefaultCacheMaxBytes, w.fn());
    if (cache.get("value", key(1)) != bytes_of(1, 10)) return "the stored entry does not read back";
    if (cache.put("value", key(2), bytes_of(2, 10)))
      return "a put into a read-only cache succeeded";
    if (w.lines.size() != 1) return "expected one warning, got " + std::to_string(w.lines.size());
    return "";
  });
  for (const auto& d : dirs) fs::permissions(d, fs::perms::owner_write, fs::perm_options::add);
  EXPECT_EQ(failure, "");
}

// Puts and gets keys 0..15 (each key's bytes fixed by the key) `rounds` times
// through `cache`; returns how many gets returned wrong bytes.
int hammer(LocalCache& cache, uint64_t seed, int rounds) {
  int wrong = 0;
  for (int r = 0; r < rounds; ++r) {
    uint64_t k = (seed * 7 + uint64_t(r) * 13) % 16;
    auto expected = bytes_of(k, 1000 + 4000 * k);
    if (r % 2 == 0) cache.put("value", key(k), expected);
    auto got = cache.get("value", key(k));
    if (got && *got != expected) ++wrong;
  }
  return wrong;
}

TEST(LocalCache, ThreadsSharingOneCacheSeeOnlyWholeEntries) {
  kiln::test::TempDir tmp;
  Warnings w;
  // Small enough that eviction runs while others read and write.
  LocalCache cache(tmp.path(), 150000, w.fn());
  std::vector<std::future<int>> wrong;
  for (uint64_t t = 0; t < 4; ++t)
    wrong.push_back(std::async(std::launch::async, [&cache, t] { return hammer(cache, t, 400); }));
  for (auto& f : wrong) EXPECT_EQ(f.get(), 0);
  EXPECT_TRUE(w.lines.empty()) << w.lines.front();
  EXPECT_LE(cache.stats().bytes, 150000u);
  for (const auto& e : fs::recursive_directory_iterator(tmp.path()))
    EXPECT_FALSE(e.path().filename().string().starts_with(".tmp-")) << e.path();
}

TEST(LocalCache, ProcessesSharingOneDirectorySeeOnlyWholeEntries) {
  kiln::test::TempDir tmp;
  std::vector<pid_t> children;
  for (uint64_t p = 0; p < 3; ++p) {
    pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      int warnings = 0;
      LocalCache cache(tmp.path(), 150000, [&](const std::string&) { ++warnings; });
      int wrong = hammer(cache, p, 400);
      ::_exit(wrong == 0 && warnings == 0 ? 0 : 1);
    }
    children.push_back(pid);
  }
  for (pid_t pid : children) {
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "child " << pid;
  }
  Warnings w;
  LocalCache cache(tmp.path(), 150000, w.fn());
  for (uint64_t k = 0; k < 16; ++k) {
    auto got = cache.get("value", key(k));
    if (got) {
      EXPECT_EQ(*got, bytes_of(k, 1000 + 4000 * k)) << k;
    }
  }
  EXPECT_TRUE(w.lines.empty());
}

TEST(LocalCache, PruneWaitsForAnotherProcessesLock) {
  kiln::test::TempDir tmp;
  LocalCache cache(tmp.path());
  ASSERT_TRUE(cache.put("value", key(1), bytes_of(1, 10)));
  int fd = ::open((tmp.path() / "lock").c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX), 0);
  auto pruned = std::async(std::launch::async, [&cache] { return cache.prune(0); });
  EXPECT_EQ(pruned.wait_for(300ms), std::future_status::timeout);
  EXPECT_TRUE(cache.contains("value", key(1)));
  // Puts do not wait for it (nor evict meanwhile).
  LocalCache small(tmp.path(), 60);
  EXPECT_TRUE(small.put("value", key(2), bytes_of(2, 10)));
  EXPECT_TRUE(small.put("value", key(3), bytes_of(3, 10)));
  ::close(fd);
  EXPECT_EQ(pruned.get().entries, 3u);
}

TEST(LocalCache, ParsesAndFormatsSizes) {
  using kiln::parse_byte_size;
  EXPECT_EQ(parse_byte_size("4096"), 4096u);
  EXPECT_EQ(parse_byte_size("4096B"), 4096u);
  EXPECT_EQ(parse_byte_size("0"), 0u);
  EXPECT_EQ(parse_byte_size("1k"), 1024u);
  EXPECT_EQ(parse_byte_size("500M"), 500ull << 20);
  EXPECT_EQ(parse_byte_size("500MB"), 500ull << 20);
  EXPECT_EQ(parse_byte_size("10G"), 10ull << 30);
  EXPECT_EQ(parse_byte_size("10GiB"), 10ull << 30);
  EXPECT_EQ(parse_byte_size("10gb"), 10ull << 30);
  EXPECT_EQ(parse_byte_size("1.5G"), 3ull << 29);
  EXPECT_EQ(parse_byte_size("2T"), 2ull << 40);
  for (const char* bad : {"", "M", "abc", "10X", "-5", "1.", ".5", "1.2.3", "1e3", "10 G", "5iB",
                          "99999999999999999999", "9000000T"})
    EXPECT_FALSE(parse_byte_size(bad).has_value()) << bad;
  using kiln::format_byte_size;
  EXPECT_EQ(format_byte_size(0), "0 B");
  EXPECT_EQ(format_byte_size(1023), "1023 B");
  EXPECT_EQ(format_byte_size(1536), "1.5 KiB");
  EXPECT_EQ(format_byte_size(500ull << 20), "500.0 MiB");
  EXPECT_EQ(format_byte_size(kiln::kDefaultCacheMaxBytes), "10.0 GiB");
}

// Sets an environment variable for one scope.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value)
      ::setenv(name, value, 1);
    else
      ::unsetenv(name);
  }
  ~ScopedEnv() {
    if (old_)
      ::setenv(name_, old_->c_str(), 1);
    else
      ::unsetenv(name_);
  }

 private:
  const char* name_;
  std::optional<std::string> old_;
};

TEST(LocalCache, DefaultDirectoryFollowsXdgThenHome) {
  {
    ScopedEnv xdg("XDG_CACHE_HOME", "/var/xdg");
    ScopedEnv home("HOME", "/home/u");
    EXPECT_EQ(kiln::default_cache_dir(), fs::path("/var/xdg/kiln"));
  }
  {
    ScopedEnv xdg("XDG_CACHE_HOME", "relative/dir");
    ScopedEnv home("HOME", "/home/u");
    EXPECT_EQ(kiln::default_cache_dir(), fs::path("/home/u/.cache/kiln"));
  }
  {
    ScopedEnv xdg("XDG_CACHE_HOME", nullptr);
    ScopedEnv home("HOME", "/home/u");
    EXPECT_EQ(kiln::default_cache_dir(), fs::path("/home/u/.cache/kiln"));
  }
  {
    ScopedEnv xdg("XDG_CACHE_HOME", "");
    ScopedEnv home("HOME", nullptr);
    EXPECT_TRUE(kiln::default_cache_dir().empty());
  }
}

}  // namespace
