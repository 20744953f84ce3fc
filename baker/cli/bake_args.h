// The options every command that bakes takes the same way, declared once:
// where and how outputs are written (-o, -j, --gltf, --preview-*,
// --pack-level) and the
// caches (--cache-dir, --no-cache, --remote-cache, --remote-cache-readonly).
// `kiln bake`, `watch` and `serve` add both, `explain` the caches.
#pragma once

#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "baker/bake/bake.h"
#include "baker/cache/bake_caches.h"
#include "baker/cli/input_options.h"

namespace kiln {

struct OutputArgs {
  std::string out_dir = "out";
  int threads = 0;  // 0: all cores
  bool gltf = false;
  bool preview_draco = false;
  bool preview_quantize = false;
  std::optional<PackLevel> pack_level;  // --pack-level; empty: the project's
};

struct CacheFlags {
  std::string dir;  // empty: default_cache_dir()
  bool off = false;
  std::string remote;
  bool remote_read_only = false;
};

// Adds -o/--out, -j/--jobs, --gltf, --preview-draco, --preview-quantize and
// --pack-level (fast|default|max; any other value is a usage error).
void add_output_options(CLI::App* cmd, OutputArgs& args);

// Adds --cache-dir, --no-cache, --remote-cache and --remote-cache-readonly;
// returns --no-cache, for options that need the cache.
CLI::Option* add_cache_options(CLI::App* cmd, CacheFlags& args);

CacheSettings cache_settings(const CacheFlags& args);

// Prints a cache's warning as "kiln: warning: ...".
void print_cache_warning(const std::string& message);

// The BakeOptions `output` and `input` ask for, through `caches` (which must
// outlive them).
BakeOptions bake_options(const OutputArgs& output, const InputArgs& input,
                         const BakeCaches& caches);

}  // namespace kiln
