// `kiln cache`: statistics, pruning and clearing of the local bake cache.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

namespace kiln {

struct CacheArgs {
  std::string action;    // "stats", "prune" or "clear", set by parsing
  std::string dir;       // empty: default_cache_dir()
  std::string max_size;  // prune's --max-size, checked by parse_byte_size
  bool json = false;     // stats as JSON
};

// Adds `cache` with its subcommands stats, prune and clear to `app`, parsing
// into `args` (which must outlive the parse). Returns the `cache` command.
CLI::App* add_cache_command(CLI::App& app, CacheArgs& args);

// Runs the parsed subcommand. Prints statistics on stdout, what prune and
// clear removed and any warning on stderr. Returns the process exit code: 0,
// or 1 (with the reason on stderr) when there is no cache directory, it is not
// a directory, or prune or clear could not remove everything they meant to.
int run_cache(const CacheArgs& args);

}  // namespace kiln
