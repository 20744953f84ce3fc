// End-to-end: `kiln cache stats|prune|clear` on caches filled through the
// store's API.
#include <chrono>
#include <regex>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "baker/cache/local_cache.h"
#include "support/run_kiln.h"
#include "support/temp_dir.h"

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

using kiln::test::kiln;
using kiln::test::quote;
using kiln::test::run_command;
using kiln::test::RunResult;

constexpr uint64_t kEntry = 24 + 1000;  // framing + payload of every entry below

kiln::Hash128 key(uint64_t i) {
  kiln::Hasher h;
  h.add(i);
  return h.finish();
}

// `values` "value" entries and one "manifest" entry, each of kEntry bytes,
// last used in the order of their keys (key 0 longest ago).
void fill(const fs::path& dir, uint64_t values) {
  kiln::LocalCache cache(dir);
  std::vector<uint8_t> payload(1000, 7);
  auto now = fs::file_time_type::clock::now();
  for (uint64_t i = 0; i <= values; ++i) {
    const char* kind = i < values ? "value" : "manifest";
    ASSERT_TRUE(cache.put(kind, key(i), payload));
    fs::last_write_time(cache.entry_path(kind, key(i)), now - std::chrono::minutes(60 - int(i)));
  }
}

TEST(CacheCli, StatsOfAMissingDirectoryIsEmpty) {
  kiln::test::TempDir tmp;
  fs::path dir = tmp.path() / "none";
  RunResult r = kiln({"cache", "stats", "--cache-dir", dir.string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("directory: " + dir.string()), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("entries:   0\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("size:      0 B (0 bytes)\n"), std::string::npos) << r.out;
  EXPECT_FALSE(fs::exists(dir)) << "stats creates nothing";
}

TEST(CacheCli, StatsPrintsEntriesSizesAndKinds) {
  kiln::test::TempDir tmp;
  fill(tmp.path(), 3);
  RunResult r = kiln({"cache", "stats", "--cache-dir", tmp.path().string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(r.err.empty()) << r.err;
  EXPECT_NE(r.out.find("entries:   4\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("size:      4.0 KiB (4096 bytes)\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  manifest   1 entry, 1.0 KiB (1024 bytes)\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  value      3 entries, 3.0 KiB (3072 bytes)\n"), std::string::npos)
      << r.out;
  EXPECT_TRUE(std::regex_search(r.out, std::regex("last used: \\d{4}-\\d\\d-\\d\\dT\\d\\d:\\d\\d:"
                                                  "\\d\\dZ to \\d{4}-\\d\\d-\\d\\dT")))
      << r.out;
}

TEST(CacheCli, StatsAsJson) {
  kiln::test::TempDir tmp;
  fill(tmp.path(), 3);
  RunResult r = kiln({"cache", "stats", "--json", "--cache-dir", tmp.path().string()});
  ASSERT_EQ(r.code, 0) << r.err;
  json j = json::parse(r.out);
  EXPECT_EQ(j["directory"], tmp.path().string());
  EXPECT_EQ(j["entries"], 4);
  EXPECT_EQ(j["bytes"], 4 * kEntry);
  EXPECT_EQ(j["kinds"]["value"]["entries"], 3);
  EXPECT_EQ(j["kinds"]["value"]["bytes"], 3 * kEntry);
  EXPECT_EQ(j["kinds"]["manifest"]["entries"], 1);
  std::regex iso("\\d{4}-\\d\\d-\\d\\dT\\d\\d:\\d\\d:\\d\\dZ");
  EXPECT_TRUE(std::regex_match(j["oldest"].get<std::string>(), iso)) << j["oldest"];
  EXPECT_TRUE(std::regex_match(j["newest"].get<std::string>(), iso)) << j["newest"];
  EXPECT_LT(j["oldest"].get<std::string>(), j["newest"].get<std::string>());

  RunResult empty =
      kiln({"cache", "stats", "--json", "--cache-dir", (tmp.path() / "none").string()});
  ASSERT_EQ(empty.code, 0) << empty.err;
  json e = json::parse(empty.out);
  EXPECT_EQ(e["entries"], 0);
  EXPECT_TRUE(e["kinds"].is_object() && e["kinds"].empty());
  EXPECT_TRUE(e["oldest"].is_null());
}

TEST(CacheCli, DefaultDirectoryIsUnderXdgCacheHome) {
  kiln::test::TempDir tmp;
  fill(tmp.path() / "kiln", 2);
  RunResult r = run_command("XDG_CACHE_HOME=" + quote(tmp.path().string()) + " " +
                            quote(KILN_BINARY) + " cache stats --json");
  ASSERT_EQ(r.code, 0) << r.err;
  json j = json::parse(r.out);
  EXPECT_EQ(j["directory"], (tmp.path() / "kiln").string());
  EXPECT_EQ(j["entries"], 3);
}

TEST(CacheCli, PruneToASizeRemovesLeastRecentlyUsed) {
  kiln::test::TempDir tmp;
  fill(tmp.path(), 4);  // value 0..3, manifest 4: 5 entries of 1 KiB
  RunResult r = kiln({"cache", "prune", "--cache-dir", tmp.path().string(), "--max-size", "3K"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("kiln: pruned 2 entries, 2.0 KiB from " + tmp.path().string() +
                       "; 3 entries left, 3.0 KiB (limit 3.0 KiB)"),
            std::string::npos)
      << r.err;
  kiln::LocalCache cache(tmp.path());
  EXPECT_FALSE(cache.contains("value", key(0)));
  EXPECT_FALSE(cache.contains("value", key(1)));
  EXPECT_TRUE(cache.contains("value", key(2)));
  EXPECT_TRUE(cache.contains("value", key(3)));
  EXPECT_TRUE(cache.contains("manifest", key(4)));

  // In bytes; the default limit (10G) removes nothing here.
  r = kiln({"cache", "prune", "--cache-dir", tmp.path().string(), "--max-size", "2048"});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("pruned 1 entry, 1.0 KiB"), std::string::npos) << r.err;
  r = kiln({"cache", "prune", "--cache-dir", tmp.path().string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("pruned 0 entries, 0 B"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("(limit 10.0 GiB)"), std::string::npos) << r.err;
  EXPECT_EQ(cache.stats().entries, 2u);
}

TEST(CacheCli, BadMaxSizeIsAUsageError) {
  kiln::test::TempDir tmp;
  fill(tmp.path(), 2);
  for (const char* bad : {"lots", "10X", "-1", "1.5.5G"}) {
    RunResult r = kiln(
        {"cache", "prune", "--cache-dir", tmp.path().string(), std::string("--max-size=") + bad});
    EXPECT_EQ(r.code, 2) << bad;
    EXPECT_NE(r.err.find("--max-size"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("expected a size such as 500M, 10G or a number of bytes"),
              std::string::npos)
        << r.err;
  }
  EXPECT_EQ(kiln::LocalCache(tmp.path()).stats().entries, 3u) << "nothing pruned";
}

TEST(CacheCli, ClearRemovesEveryEntry) {
  kiln::test::TempDir tmp;
  fill(tmp.path(), 3);
  RunResult r = kiln({"cache", "clear", "--cache-dir", tmp.path().string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("kiln: cleared 4 entries, 4.0 KiB from " + tmp.path().string()),
            std::string::npos)
      << r.err;
  EXPECT_EQ(kiln::LocalCache(tmp.path()).stats().entries, 0u);
  r = kiln({"cache", "clear", "--cache-dir", tmp.path().string()});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("cleared 0 entries"), std::string::npos) << r.err;
}

TEST(CacheCli, CacheDirThatIsAFileIsAnError) {
  kiln::test::TempDir tmp;
  fs::path file = tmp.write("file", "x");
  for (const char* action : {"stats", "prune", "clear"}) {
    RunResult r = kiln({"cache", action, "--cache-dir", file.string()});
    EXPECT_EQ(r.code, 1) << action;
    EXPECT_NE(r.err.find(file.string() + ": not a directory"), std::string::npos) << r.err;
  }
}

TEST(CacheCli, CacheNeedsASubcommand) {
  RunResult r = kiln({"cache"});
  EXPECT_EQ(r.code, 2);
  r = kiln({"cache", "shrink"});
  EXPECT_EQ(r.code, 2);
  for (const char* action : {"stats", "prune", "clear"}) {
    RunResult h = kiln({"cache", action, "--help"});
    EXPECT_EQ(h.code, 0) << action;
    EXPECT_NE(h.out.find("--cache-dir DIR"), std::string::npos) << h.out;
  }
}

}  // namespace
