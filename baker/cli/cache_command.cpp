#include "baker/cli/cache_command.h"

#include <time.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "baker/cache/local_cache.h"

namespace kiln {

namespace {

namespace fs = std::filesystem;

// UTC, to the second, in ISO 8601: "2025-01-31T12:00:00Z".
std::string format_time(fs::file_time_type t) {
  auto sys = std::chrono::time_point_cast<std::chrono::system_clock::duration>(
      std::chrono::file_clock::to_sys(t));
  time_t secs = std::chrono::system_clock::to_time_t(sys);
  struct tm tm {};
  gmtime_r(&secs, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

std::string entries_text(uint64_t n) {
  return fmt::format("{} entr{}", n, n == 1 ? "y" : "ies");
}

std::string size_text(uint64_t bytes) {
  return fmt::format("{} ({} bytes)", format_byte_size(bytes), bytes);
}

int print_stats(const LocalCache& cache, bool json) {
  CacheStats s = cache.stats();
  if (json) {
    nlohmann::json kinds = nlohmann::json::object();
    for (const auto& [kind, u] : s.kinds)
      kinds[kind] = {{"entries", u.entries}, {"bytes", u.bytes}};
    nlohmann::json j = {{"directory", cache.dir().string()},
                        {"entries", s.entries},
                        {"bytes", s.bytes},
                        {"kinds", kinds},
                        {"oldest", nullptr},
                        {"newest", nullptr}};
    if (s.oldest) j["oldest"] = format_time(*s.oldest);
    if (s.newest) j["newest"] = format_time(*s.newest);
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  fmt::print("directory: {}\n", cache.dir().string());
  fmt::print("entries:   {}\n", s.entries);
  fmt::print("size:      {}\n", size_text(s.bytes));
  for (const auto& [kind, u] : s.kinds)
    fmt::print("  {:<10} {}, {}\n", kind, entries_text(u.entries), size_text(u.bytes));
  if (s.oldest && s.newest)
    fmt::print("last used: {} to {}\n", format_time(*s.oldest), format_time(*s.newest));
  return 0;
}

}  // namespace

CLI::App* add_cache_command(CLI::App& app, CacheArgs& args) {
  CLI::App* cmd =
      app.add_subcommand("cache", "Show, prune or clear the cache of bake results (docs/cache.md)");
  cmd->require_subcommand(1);
  const std::string dir_help = "Cache directory (default: $XDG_CACHE_HOME/kiln or ~/.cache/kiln)";

  CLI::App* stats = cmd->add_subcommand("stats", "Print entries and sizes, in all and per kind");
  stats->add_option("--cache-dir", args.dir, dir_help)->type_name("DIR");
  stats->add_flag("--json", args.json, "As JSON");
  stats->final_callback([&args] { args.action = "stats"; });

  CLI::App* prune = cmd->add_subcommand(
      "prune", "Remove least recently used entries until the cache fits in SIZE");
  prune->add_option("--cache-dir", args.dir, dir_help)->type_name("DIR");
  CLI::Validator size_check(
      [](std::string& text) -> std::string {
        if (parse_byte_size(text)) return "";
        return "expected a size such as 500M, 10G or a number of bytes, got '" + text + "'";
      },
      "");
  prune->add_option("--max-size", args.max_size, "Size to prune to, e.g. 500M or 10G (default 10G)")
      ->type_name("SIZE")
      ->check(size_check);
  prune->final_callback([&args] { args.action = "prune"; });

  CLI::App* clear = cmd->add_subcommand("clear", "Remove every entry");
  clear->add_option("--cache-dir", args.dir, dir_help)->type_name("DIR");
  clear->final_callback([&args] { args.action = "clear"; });
  return cmd;
}

int run_cache(const CacheArgs& args) {
  fs::path dir = args.dir.empty() ? default_cache_dir() : fs::path(args.dir);
  if (dir.empty()) {
    fmt::print(stderr,
               "kiln: error: no cache directory: set XDG_CACHE_HOME or HOME, or pass "
               "--cache-dir\n");
    return 1;
  }
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_directory(dir, ec)) {
    fmt::print(stderr, "kiln: error: {}: not a directory\n", dir.string());
    return 1;
  }
  bool warned = false;
  LocalCache cache(dir, kDefaultCacheMaxBytes, [&warned](const std::string& message) {
    fmt::print(stderr, "kiln: warning: {}\n", message);
    warned = true;
  });
  if (args.action == "stats") return print_stats(cache, args.json);
  if (args.action == "prune") {
    uint64_t max_bytes =
        args.max_size.empty() ? kDefaultCacheMaxBytes : parse_byte_size(args.max_size).value_or(0);
    CacheRemoved r = cache.prune(max_bytes);
    CacheStats left = cache.stats();
    fmt::print(stderr, "kiln: pruned {}, {} from {}; {} left, {} (limit {})\n",
               entries_text(r.entries), format_byte_size(r.bytes), dir.string(),
               entries_text(left.entries), format_byte_size(left.bytes),
               format_byte_size(max_bytes));
    if (r.temporaries > 0)
      fmt::print(stderr, "kiln: removed {} stale temporary file{}\n", r.temporaries,
                 r.temporaries == 1 ? "" : "s");
    return warned ? 1 : 0;
  }
  if (args.action == "clear") {
    CacheRemoved r = cache.clear();
    fmt::print(stderr, "kiln: cleared {}, {} from {}\n", entries_text(r.entries),
               format_byte_size(r.bytes), dir.string());
    return warned ? 1 : 0;
  }
  return 1;
}

}  // namespace kiln
